#include "service/ingest/ingest_files.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <span>

#include "ingest/columns.h"
#include "ingest/encoding.h"
#include "ingest/huge_pages.h"
#include "service/store/sha256.h"

namespace ltd::ingest {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

thread_local IngestTimings g_timings;

// Appends `s` as a JSON string literal (RFC 8259 escaping; UTF-8 passed through).
void append_json_string(std::string& out, std::string_view s) {
  out.push_back('"');
  for (char ch : s) {
    auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out.push_back(ch);
        }
    }
  }
  out.push_back('"');
}

// [[key, value], ...]: keeps order and repeated keys exactly as found.
std::string pairs_json(const std::vector<std::pair<std::string, std::string>>& pairs) {
  std::string out = "[";
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (i) out.push_back(',');
    out.push_back('[');
    append_json_string(out, pairs[i].first);
    out.push_back(',');
    append_json_string(out, pairs[i].second);
    out.push_back(']');
  }
  out.push_back(']');
  return out;
}

// {"column": "raw text", ...}. A name repeated in the header keeps every column:
// the k-th column of one name is stored under "name#k" (k >= 2; docs/store.md).
void extra_json(std::string& out,
                std::span<const std::pair<std::string_view, std::string_view>> extra) {
  out.clear();
  out.push_back('{');
  for (std::size_t i = 0; i < extra.size(); ++i) {
    int before = 0;
    for (std::size_t j = 0; j < i; ++j) before += extra[j].first == extra[i].first;
    if (out.size() > 1) out.push_back(',');
    if (before == 0) {
      append_json_string(out, extra[i].first);
    } else {
      append_json_string(out, std::string(extra[i].first) + "#" + std::to_string(before + 1));
    }
    out.push_back(':');
    append_json_string(out, extra[i].second);
  }
  out.push_back('}');
}

std::string columns_json(const std::vector<std::string>& cols) {
  std::string out = "[";
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (i) out.push_back(',');
    append_json_string(out, cols[i]);
  }
  out.push_back(']');
  return out;
}

const char* mode_text(HandleMode m) {
  switch (m) {
    case HandleMode::Idle:
      return "idle";
    case HandleMode::Traction:
      return "traction";
    case HandleMode::Brake:
      return "brake";
  }
  return "idle";
}

bool is_constraint(const store::SqliteError& e) { return (e.code & 0xff) == SQLITE_CONSTRAINT; }


struct Existing {
  std::int64_t file_id;
  std::optional<std::int64_t> trip_id;
  std::int64_t rows;
};

std::optional<Existing> find_file(store::Connection& db, const std::string& sha) {
  store::Statement st = db.prepare(
      "SELECT f.id, t.id, coalesce(t.row_count, 0) FROM files f "
      "LEFT JOIN file_copies c ON c.file_id = f.id "
      "LEFT JOIN trips t ON t.id = coalesce(c.trip_id, "
      "(SELECT min(id) FROM trips WHERE file_id = f.id)) WHERE f.sha256 = ?1");
  st.bind(1, sha);
  if (!st.step()) return std::nullopt;
  return Existing{st.int64(0), st.opt_int64(1), st.int64(2)};
}

constexpr std::string_view kInsertFile =
    "INSERT INTO files (sha256, name, size, encoding, separator, km_unit, ingested_at, columns) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), ?7)";

constexpr std::string_view kInsertTrip =
    "INSERT INTO trips (id, file_id, train_number, driver_id, driver_name, co_driver_id, loco_type, "
    "loco_number, route, service_kind, loco_role, device, depot, start_station, end_station, "
    "start_date, gross_t, cars, length_units, payload_t, loaded_cars, empty_cars, "
    "passenger_cars, pipe_standard_kpa, formation, start_ms, end_ms, row_count, facts) VALUES "
    "(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, "
    "?20, ?21, ?22, ?23, ?24, ?25, ?26, ?27, ?28, ?29)";

constexpr std::string_view kInsertRecord =
    "INSERT INTO records (trip_id, seq, line, source_seq, time_ms, event_name, event_code, "
    "route_id, km_post_m, distance_m, signal_id, signal_type, cab_signal, speed_kmh, limit_kmh, "
    "handle_state, neutral, direction, mode, handle_level, pipe_kpa, cylinder_kpa, eq_res_kpa, "
    "eq_res2_kpa, rpm_current, other, extra) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, "
    "?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24, ?25, ?26, ?27)";

constexpr int kRecordParams = 27;
// Rows per multi-row INSERT: 1024 (27 648 parameters) measured ~7 % less CPU than
// 256; fewer when the SQLite build allows fewer parameters (see chunk_rows).
constexpr std::size_t kMaxChunk = 1024;

std::size_t chunk_rows(store::Connection& db) {
  const int limit = sqlite3_limit(db.handle(), SQLITE_LIMIT_VARIABLE_NUMBER, -1);
  const std::size_t fit = limit > 0 ? static_cast<std::size_t>(limit) / kRecordParams : 1;
  return std::max<std::size_t>(1, std::min(kMaxChunk, fit));
}

std::string records_insert_sql(std::size_t rows) {
  std::string sql(kInsertRecord.substr(0, kInsertRecord.find("VALUES")));
  sql += "VALUES ";
  for (std::size_t r = 0; r < rows; ++r) {
    sql += r ? ",(" : "(";
    for (int c = 0; c < kRecordParams; ++c) sql += c ? ",?" : "?";
    sql += ')';
  }
  return sql;
}

std::string base_name(const std::string& name) {
  auto fn = std::filesystem::path(name).filename().string();
  return fn.empty() ? name : fn;
}

// Every stored text is valid UTF-8 (docs/store.md "File names"): each byte that
// does not belong to well-formed UTF-8 becomes U+FFFD.
std::string replace_invalid_utf8(std::string_view s) {
  std::string out;
  for (;;) {
    const std::size_t bad = find_invalid_utf8(s);
    if (bad == std::string_view::npos) break;
    out.append(s.substr(0, bad)).append("\xEF\xBF\xBD");
    s.remove_prefix(bad + 1);
  }
  out.append(s);
  return out;
}

std::string hex_of(std::string_view s) {
  return store::hex_lower(reinterpret_cast<const unsigned char*>(s.data()), s.size());
}

// The file name as stored: base name, valid UTF-8.
std::string stored_file_name(const std::string& name) { return replace_invalid_utf8(base_name(name)); }

// 0-based file column holding `kind`, npos when the file has none.
std::size_t column_index(const std::vector<std::string>& cols, Column kind) {
  for (std::size_t i = 0; i < cols.size(); ++i)
    if (column_for(cols[i]) == kind) return i;
  return std::string::npos;
}

// The file column a store CHECK failure is about: "CHECK constraint failed:
// speed_kmh BETWEEN 0 AND 400" -> the column read into speed_kmh (the store's
// column names are the English aliases). npos when it cannot tell.
std::size_t refused_column(const std::vector<std::string>& cols, std::string_view msg) {
  const std::string_view tag = "constraint failed: ";
  const std::size_t p = msg.find(tag);
  if (p == std::string_view::npos) return std::string::npos;
  std::string_view c = msg.substr(p + tag.size());
  c = c.substr(0, c.find_first_of(" <>=!(,"));
  if (c == "seq" || c == "line" || c == "source_seq") return std::string::npos;  // ours
  if (c == "event_code") return column_index(cols, Column::kEvent);
  Column kind = column_for(c);
  if (c == "mode" || kind == Column::kNeutral || kind == Column::kDirection) {
    const std::size_t hs = column_index(cols, Column::kHandleState);
    if (hs != std::string::npos) return hs;
    kind = c == "mode" ? Column::kTractionBrake : kind;
  }
  return kind == Column::kUnknown ? std::string::npos : column_index(cols, kind);
}

// Foreign keys off for one ingest transaction (set before BEGIN, restored after
// COMMIT / ROLLBACK: the pragma is a no-op inside a transaction). The ingest
// writes records of one new trip id, then that trips row, then checks it
// (StoreSink::end): the references are verified once per file instead of one
// parent lookup per row (and, deferred, a scan of the file's records at the
// trips insert): about 0.25 s per million rows.
class ForeignKeysOff {
 public:
  explicit ForeignKeysOff(store::Connection& db) : db_(db) { db_.exec("PRAGMA foreign_keys=OFF"); }
  ~ForeignKeysOff() {
    try {
      db_.exec("PRAGMA foreign_keys=ON");
    } catch (...) {
    }
  }
  ForeignKeysOff(const ForeignKeysOff&) = delete;
  ForeignKeysOff& operator=(const ForeignKeysOff&) = delete;

 private:
  store::Connection& db_;
};

// Asks the caller to parse again with the km unit forced (see StoreSink).
struct KmUnitRedo {
  std::string unit;
};

// The file is another copy of a stored trip (docs/store.md "Trip identity"): the
// caller rolls back and reports it as a duplicate of that trip.
struct SameTrip {
  std::int64_t trip_id = 0, file_id = 0, rows = 0;
  std::string rule;  // "content" | "same-trip" (file_copies.rule)
};

// The facts of a files row (the parsed file's, or a copy's).
struct FileFacts {
  std::string encoding;
  char separator = ',';
  std::string km_unit;
  std::vector<std::string> columns;
};

// Inserts the files row; returns its id. A CHECK refusal is the file's fault.
std::int64_t insert_file_row(store::Connection& db, const std::string& sha,
                             const std::string& name, std::int64_t size, const FileFacts& f) {
  try {
    store::Statement st = db.prepare(kInsertFile);
    st.bind(1, sha).bind(2, stored_file_name(name)).bind(3, size).bind(4, f.encoding);
    st.bind(5, f.separator ? std::string_view(&f.separator, 1) : std::string_view(""))
        .bind(6, f.km_unit)
        .bind(7, columns_json(f.columns));
    st.run();
  } catch (const store::SqliteError& e) {
    if (!is_constraint(e)) throw;
    throw ParseError(name, 1, 1, "", std::string("store refused file facts: ") + e.what());
  }
  return db.last_insert_rowid();
}

// The stored trip whose canonical content hash is `content_sha256`, if any.
std::optional<SameTrip> stored_same_content(store::Connection& db,
                                            const std::string& content_sha256) {
  store::Statement st = db.prepare(
      "SELECT t.id, t.file_id, t.row_count FROM trip_contents c JOIN trips t ON t.id = c.trip_id "
      "WHERE c.sha256 = ?1 ORDER BY t.id LIMIT 1");
  st.bind(1, content_sha256);
  if (!st.step()) return std::nullopt;
  return SameTrip{st.int64(0), st.int64(1), st.int64(2), "content"};
}

// Thrown by StoreSink::end when the parsed file is a copy of a stored trip: the
// caller rolls the parse back and stores the file as a copy (store_copy).
struct Copy {
  SameTrip same;
  FileFacts facts;
};

// Only across formats (a binary record against a text export, either way round): two
// text exports of one record stay two trips, as before (docs/store.md).
std::optional<SameTrip> stored_same_trip(store::Connection& db, std::int64_t start_ms,
                                         std::int64_t end_ms, const TripHeader& h,
                                         bool binary) {
  store::Statement st = db.prepare(
      "SELECT t.id, t.file_id, t.row_count FROM trips t JOIN files f ON f.id = t.file_id "
      "WHERE t.start_ms = ?1 AND abs(t.end_ms - ?2) <= ?3 "
      "AND (t.train_number IS NULL OR ?4 IS NULL OR t.train_number = ?4) "
      "AND (t.driver_id IS NULL OR ?5 IS NULL OR t.driver_id = ?5) "
      "AND (t.loco_number IS NULL OR ?6 IS NULL OR t.loco_number = ?6) "
      "AND (f.encoding = 'lkj-binary') <> ?7 ORDER BY t.id LIMIT 1");
  st.bind(1, start_ms).bind(2, end_ms).bind(3, kSameTripEndToleranceMs);
  st.bind(4, h.train_number).bind(5, h.driver_id).bind(6, h.loco_number);
  st.bind(7, binary ? 1 : 0);
  if (!st.step()) return std::nullopt;
  return SameTrip{st.int64(0), st.int64(1), st.int64(2), "same-trip"};
}

// Streams parsed rows into the store inside the caller's transaction:
//   begin: the trip id (max + 1; the files and trips rows go in at the end, when
//          the km unit, start/end and row count are known), the prepared
//          statements;
//   row:   the pipeline's checks (clock back-steps), km post to metres, then into
//          a chunk-row slot buffer bound to one multi-row INSERT when full;
//   end:   the tail, the files and trips rows, and the foreign-key check of
//          everything written (the caller runs it under ForeignKeysOff).
// km unit "auto" (§7 of lkj-format.md) depends on every value; the sink guesses
// it from the first km value (a decimal below 10 000 -> km) and end() throws
// KmUnitRedo when the final decision differs, so the caller rolls back and
// parses again with the decided unit forced: same stored content, paid only by
// files whose first km post misleads.
class StoreSink final : public RowSink {
 public:
  StoreSink(store::Connection& db, const std::string& name, const std::string& sha,
            std::int64_t size, bool rows_in_metres)
      : db_(db), name_(name), sha_(sha), size_(size), rows_in_metres_(rows_in_metres) {}

  void begin(const ParsedFile& f) override {
    cols_ = f.columns;
    time_col_ = column_index(cols_, Column::kTime);
    km_unit_ = rows_in_metres_ ? "m" : f.km_unit;
    {
      store::Statement st = db_.prepare("SELECT coalesce(max(id), 0) + 1 FROM trips");
      st.step();
      trip_id_ = st.int64(0);
    }
    one_ = db_.prepare(records_insert_sql(1));  // `many_` when the first chunk fills
  }

  void row(const RowView& v) override {
    if (have_prev_) {
      const std::int64_t back = prev_ms_ - v.time_ms;
      if (back > kMaxClockBackstepMs) {
        throw ParseError(name_, v.line, col_no(time_col_), col_name(time_col_, "时间"),
                         "time goes backwards by " + std::to_string(back / 1000) +
                             " s (more than a day) after line " + std::to_string(prev_line_));
      }
    }
    have_prev_ = true;
    prev_ms_ = v.time_ms;
    prev_line_ = v.line;
    start_ms_ = std::min(start_ms_, v.time_ms);
    end_ms_ = std::max(end_ms_, v.time_ms);

    Slot& s = slots_[fill_];
    s.v = v;
    s.v.extra = {};
    s.seq = ++rows_;
    if (!v.stable) {  // views into per-row scratch: copy them into the slot
      std::string_view* texts[] = {&s.v.event_name, &s.v.route_id,     &s.v.signal_id,
                                   &s.v.signal_type, &s.v.cab_signal, &s.v.handle_state,
                                   &s.v.other};
      std::size_t total = 0;
      for (auto* t : texts) total += t->size();
      s.text.clear();
      s.text.reserve(total);  // no reallocation below: views stay valid
      for (auto* t : texts) {
        const std::size_t off = s.text.size();
        s.text.append(*t);
        *t = std::string_view(s.text.data() + off, t->size());
      }
    }
    s.has_extra = !v.extra.empty();
    if (s.has_extra) extra_json(s.extra, v.extra);
    if (v.km_post) {
      if (km_unit_.empty()) {  // guess; checked in end()
        km_unit_ = v.km_post_decimal && std::fabs(*v.km_post) < 10000.0 ? "km" : "m";
        guessed_ = true;
      }
      s.v.km_post = km_post_metres(*v.km_post, km_unit_);
    }
    hash_slot(s);
    if (++fill_ == chunk_) flush_chunk();
  }

  void end(const ParsedFile& f) override {
    for (std::size_t k = 0; k < fill_; ++k) insert_one(slots_[k]);
    fill_ = 0;
    if (rows_ == 0) throw ParseError(name_, 1, 1, "", "file has no record rows");
    if (guessed_ && km_unit_ != f.km_unit) throw KmUnitRedo{f.km_unit};
    const TripHeader& h = f.header;
    hash_header(h);
    const std::string content = hash_.finish_hex();
    const FileFacts facts{f.encoding, f.separator, f.km_unit, f.columns};
    auto same = stored_same_content(db_, content);
    if (!same) same = stored_same_trip(db_, start_ms_, end_ms_, h, f.encoding == "lkj-binary");
    if (same) throw Copy{*same, facts};
    file_id_ = insert_file_row(db_, sha_, name_, size_, facts);
    warnings_ = f.warnings;
    warning_count_ = f.warning_count;
    try {
      store::Statement st = db_.prepare(kInsertTrip);
      st.bind(1, trip_id_).bind(2, file_id_).bind(3, h.train_number).bind(4, h.driver_id);
      st.bind(5, h.driver_name).bind(6, h.co_driver_id).bind(7, h.loco_type);
      st.bind(8, h.loco_number).bind(9, h.route).bind(10, h.service_kind).bind(11, h.loco_role);
      st.bind(12, h.device).bind(13, h.depot).bind(14, h.start_station).bind(15, h.end_station);
      st.bind(16, h.start_date).bind(17, h.gross_t).bind(18, h.cars).bind(19, h.length_units);
      st.bind(20, h.payload_t).bind(21, h.loaded_cars).bind(22, h.empty_cars);
      st.bind(23, h.passenger_cars).bind(24, h.pipe_standard_kpa).bind(25, h.formation);
      st.bind(26, start_ms_).bind(27, end_ms_).bind(28, rows_);
      // A file name that was not UTF-8 is stored with U+FFFD; its bytes are kept here.
      const std::string raw_name = base_name(name_);
      if (find_invalid_utf8(raw_name) != std::string_view::npos) {
        auto facts = h.facts;
        facts.emplace_back("file_name_hex", hex_of(raw_name));
        st.bind(29, pairs_json(facts));
      } else {
        st.bind(29, pairs_json(h.facts));
      }
      st.run();
    } catch (const store::SqliteError& e) {
      if (!is_constraint(e)) throw;
      throw ParseError(name_, 1, 1, "", std::string("store refused trip header: ") + e.what());
    }
    store::Statement ct = db_.prepare("INSERT INTO trip_contents (trip_id, sha256) VALUES (?1, ?2)");
    ct.bind(1, trip_id_).bind(2, content);
    ct.run();
    // What foreign_keys would have checked: every record written references
    // trip_id_, the trip references file_id_. Both rows must now exist.
    store::Statement fk = db_.prepare(
        "SELECT count(*) FROM trips t JOIN files f ON f.id = t.file_id "
        "WHERE t.id = ?1 AND f.id = ?2");
    fk.bind(1, trip_id_).bind(2, file_id_);
    if (!fk.step() || fk.int64(0) != 1)
      throw store::SqliteError("ingest: foreign key check failed for trip " +
                                   std::to_string(trip_id_),
                               SQLITE_CONSTRAINT_FOREIGNKEY);
  }

  IngestResult result() const {
    IngestResult r;
    r.path = name_;
    r.sha256 = sha_;
    r.status = IngestStatus::kIngested;
    r.file_id = file_id_;
    r.trip_id = trip_id_;
    r.rows = rows_;
    r.warnings = warnings_;
    r.warning_count = warning_count_;
    return r;
  }
  double insert_s() const { return insert_s_; }

 private:
  struct Slot {
    RowView v;           // text views into the input, or into `text`
    std::int64_t seq = 0;
    std::string text;    // copies of per-row scratch views
    std::string extra;   // JSON of the unknown columns when has_extra
    bool has_extra = false;
  };

  static std::int64_t col_no(std::size_t c) {
    return c == std::string::npos ? 0 : static_cast<std::int64_t>(c) + 1;
  }
  std::string col_name(std::size_t c, const char* fallback) const {
    return c < cols_.size() ? cols_[c] : std::string(fallback);
  }

  // Binds one record at parameters b+1 .. b+27; text without copying (SQLITE_STATIC:
  // the slot outlives the step).
  void bind_slot(sqlite3_stmt* st, int b, const Slot& s) const {
    const RowView& r = s.v;
    int rc = SQLITE_OK;
    auto i64 = [&](int i, std::int64_t x) { rc |= sqlite3_bind_int64(st, b + i, x); };
    auto null = [&](int i) { rc |= sqlite3_bind_null(st, b + i); };
    auto oint = [&](int i, const auto& x) {
      if (x)
        i64(i, static_cast<std::int64_t>(*x));
      else
        null(i);
    };
    auto oreal = [&](int i, const std::optional<double>& x) {
      if (x)
        rc |= sqlite3_bind_double(st, b + i, *x);
      else
        null(i);
    };
    auto text = [&](int i, std::string_view t) {
      if (t.empty())
        null(i);
      else
        rc |= sqlite3_bind_text(st, b + i, t.data(), static_cast<int>(t.size()), SQLITE_STATIC);
    };
    i64(1, trip_id_);
    i64(2, s.seq);
    i64(3, r.line);
    oint(4, r.seq);
    i64(5, r.time_ms);
    rc |= sqlite3_bind_text(st, b + 6, r.event_name.data(), static_cast<int>(r.event_name.size()),
                            SQLITE_STATIC);
    oint(7, r.event_code);
    text(8, r.route_id);
    oreal(9, r.km_post);
    oreal(10, r.distance_m);
    text(11, r.signal_id);
    text(12, r.signal_type);
    text(13, r.cab_signal);
    oreal(14, r.speed_kmh);
    oreal(15, r.limit_kmh);
    text(16, r.handle_state);
    oint(17, r.neutral);
    oint(18, r.direction);
    if (r.mode)
      text(19, mode_text(*r.mode));
    else
      null(19);
    oreal(20, r.handle_level);
    oreal(21, r.pipe_kpa);
    oreal(22, r.cylinder_kpa);
    oreal(23, r.eq_res_kpa);
    oreal(24, r.eq_res2_kpa);
    oreal(25, r.rpm_current);
    text(26, r.other);
    if (s.has_extra)
      text(27, s.extra);
    else
      null(27);
    if (rc != SQLITE_OK) throw store::SqliteError("bind record", rc);
  }

  // An optional integer of any width: its value, or NULL.
  template <class T>
  static void hash_opt_int(store::TripContentHash& h, const std::optional<T>& x) {
    if (x)
      h.integer(static_cast<std::int64_t>(*x));
    else
      h.null();
  }

  // The slot's values into the canonical content hash, exactly as bind_slot binds
  // them (empty text = NULL; kRecordFields order, service/store/trip_identity.h).
  void hash_slot(const Slot& s) {
    const RowView& r = s.v;
    store::TripContentHash& h = hash_;
    auto text = [&](std::string_view t) { t.empty() ? h.null() : h.text(t); };
    auto oint = [&](const auto& x) { hash_opt_int(h, x); };
    h.record();
    oint(r.seq);
    h.integer(r.time_ms);
    h.text(r.event_name);
    oint(r.event_code);
    text(r.route_id);
    h.real(r.km_post);
    h.real(r.distance_m);
    text(r.signal_id);
    text(r.signal_type);
    text(r.cab_signal);
    h.real(r.speed_kmh);
    h.real(r.limit_kmh);
    text(r.handle_state);
    oint(r.neutral);
    oint(r.direction);
    if (r.mode)
      h.text(mode_text(*r.mode));
    else
      h.null();
    h.real(r.handle_level);
    h.real(r.pipe_kpa);
    h.real(r.cylinder_kpa);
    h.real(r.eq_res_kpa);
    h.real(r.eq_res2_kpa);
    h.real(r.rpm_current);
    text(r.other);
    if (s.has_extra)
      h.text(s.extra);
    else
      h.null();
  }

  // The header as kInsertTrip binds it (kHeaderFields order).
  void hash_header(const TripHeader& t) {
    store::TripContentHash& h = hash_;
    auto text = [&](const std::optional<std::string>& v) { v ? h.text(*v) : h.null(); };
    auto oint = [&](const std::optional<int>& v) { hash_opt_int(h, v); };
    h.header();
    for (const auto* v : {&t.train_number, &t.driver_id, &t.driver_name, &t.co_driver_id,
                          &t.loco_type, &t.loco_number, &t.route, &t.service_kind, &t.loco_role,
                          &t.device, &t.depot, &t.start_station, &t.end_station, &t.start_date})
      text(*v);
    h.real(t.gross_t);
    oint(t.cars);
    h.real(t.length_units);
    h.real(t.payload_t);
    oint(t.loaded_cars);
    oint(t.empty_cars);
    oint(t.passenger_cars);
    h.real(t.pipe_standard_kpa);
    text(t.formation);
  }

  void insert_one(const Slot& s) {
    try {
      bind_slot(one_->handle(), 0, s);
      one_->run();
    } catch (const store::SqliteError& e) {
      if (!is_constraint(e)) throw;
      const std::size_t c = refused_column(cols_, e.what());
      throw ParseError(name_, s.v.line, col_no(c), col_name(c, ""),
                       std::string("store refused row: ") + e.what());
    }
  }

  void flush_chunk() {
    const auto t0 = Clock::now();
    // Compiled on first use: a file shorter than a chunk does not pay for it.
    if (!many_) many_ = db_.prepare(records_insert_sql(chunk_));
    try {
      for (std::size_t k = 0; k < chunk_; ++k)
        bind_slot(many_->handle(), static_cast<int>(k) * kRecordParams, slots_[k]);
      many_->run();
    } catch (const store::SqliteError& e) {
      if (!is_constraint(e)) throw;
      // The statement was rolled back as a whole: find the row to blame.
      many_->reset();
      for (std::size_t k = 0; k < chunk_; ++k) insert_one(slots_[k]);
      throw;  // unreachable unless the constraint depends on the batch
    }
    fill_ = 0;
    insert_s_ += seconds_since(t0);
  }

  store::Connection& db_;
  const std::string& name_;
  const std::string& sha_;
  std::int64_t size_;
  bool rows_in_metres_;
  std::vector<std::string> cols_;
  std::size_t time_col_ = std::string::npos;
  std::string km_unit_;  // "m" | "km" in use; "" until decided or guessed
  bool guessed_ = false;
  std::int64_t file_id_ = 0, trip_id_ = 0, rows_ = 0;
  std::vector<ParseWarning> warnings_;
  std::int64_t warning_count_ = 0;
  std::int64_t start_ms_ = std::numeric_limits<std::int64_t>::max();
  std::int64_t end_ms_ = std::numeric_limits<std::int64_t>::min();
  bool have_prev_ = false;
  std::int64_t prev_ms_ = 0, prev_line_ = 0;
  std::optional<store::Statement> one_, many_;
  std::size_t chunk_ = chunk_rows(db_);
  std::vector<Slot> slots_ = std::vector<Slot>(chunk_);
  std::size_t fill_ = 0;
  double insert_s_ = 0;
  store::TripContentHash hash_;
};

std::optional<Existing> duplicate_of(store::Connection& db, const std::string& sha,
                                     const std::string& name, IngestResult* r) {
  auto e = find_file(db, sha);
  if (e) {
    r->path = name;
    r->sha256 = sha;
    r->status = IngestStatus::kDuplicate;
    r->duplicate_of = "file";
    r->file_id = e->file_id;
    r->trip_id = e->trip_id;
    r->rows = e->rows;
  }
  return e;
}

IngestResult same_trip_result(const std::string& name, const std::string& sha,
                              const SameTrip& same, const std::string& format) {
  IngestResult r;
  r.copy_rule = same.rule;
  r.path = name;
  r.sha256 = sha;
  r.status = IngestStatus::kDuplicate;
  r.duplicate_of = "trip";
  r.trip_id = same.trip_id;
  r.file_id = same.file_id;
  r.rows = same.rows;
  r.format = format;
  return r;
}

// A file that is a copy of a stored trip (docs/store.md "Trip identity"), after its
// parse was rolled back: its files row and its file_copies row, in one transaction.
// Nothing of its records is kept twice; ingesting the same bytes again is a
// duplicate of this file.
IngestResult store_copy(store::Connection& db, const std::string& name, const std::string& sha,
                        std::int64_t size, const Copy& c, const std::string& format) {
  store::Transaction tx(db);
  IngestResult again;
  if (duplicate_of(db, sha, name, &again)) {  // another process stored these bytes meanwhile
    again.format = format;
    return again;
  }
  const std::int64_t file_id = insert_file_row(db, sha, name, size, c.facts);
  store::Statement st = db.prepare(
      "INSERT INTO file_copies (file_id, trip_id, rule, name_hex) VALUES (?1, ?2, ?3, ?4)");
  st.bind(1, file_id).bind(2, c.same.trip_id).bind(3, c.same.rule);
  const std::string raw_name = base_name(name);
  if (find_invalid_utf8(raw_name) != std::string_view::npos)
    st.bind(4, hex_of(raw_name));
  else
    st.bind_null(4);
  st.run();
  tx.commit();
  return same_trip_result(name, sha, c.same, format);
}

}  // namespace

std::string_view to_string(IngestStatus s) {
  switch (s) {
    case IngestStatus::kIngested:
      return "ingested";
    case IngestStatus::kDuplicate:
      return "duplicate";
    case IngestStatus::kRejected:
      return "rejected";
  }
  return "rejected";
}

const IngestTimings& last_ingest_timings() { return g_timings; }

IngestResult store_parsed(store::Store& store, const ParsedFile& f, const std::string& name,
                          const std::string& sha, std::int64_t size) {
  store::Connection& db = store.db();
  std::optional<ForeignKeysOff> fk_off(std::in_place, db);  // outlives the transaction
  store::Transaction tx(db);
  IngestResult r;
  // Re-check under the write lock: another process may have ingested it.
  if (duplicate_of(db, sha, name, &r)) return r;  // rollback of an empty transaction
  StoreSink sink(db, name, sha, size, /*rows_in_metres=*/true);
  if (f.encoding == "lkj-binary") r.format = "lkj-binary";
  sink.begin(f);
  std::vector<std::pair<std::string_view, std::string_view>> extra;
  for (const RecordRow& row : f.rows) {
    RowView v;
    auto text = [](const std::optional<std::string>& s) {
      return s ? std::string_view(*s) : std::string_view();
    };
    v.line = row.line;
    v.seq = row.seq;
    v.time_ms = row.time_ms;
    v.event_name = row.event_name;
    v.event_code = row.event_code;
    v.route_id = text(row.route_id);
    v.km_post = row.km_post_m;
    v.distance_m = row.distance_m;
    v.signal_id = text(row.signal_id);
    v.signal_type = text(row.signal_type);
    v.cab_signal = text(row.cab_signal);
    v.speed_kmh = row.speed_kmh;
    v.limit_kmh = row.limit_kmh;
    v.handle_state = text(row.handle_state);
    v.neutral = row.neutral;
    v.direction = row.direction;
    v.mode = row.mode;
    v.handle_level = row.handle_level;
    v.pipe_kpa = row.pipe_kpa;
    v.cylinder_kpa = row.cylinder_kpa;
    v.eq_res_kpa = row.eq_res_kpa;
    v.eq_res2_kpa = row.eq_res2_kpa;
    v.rpm_current = row.rpm_current;
    v.other = text(row.other);
    extra.assign(row.extra.begin(), row.extra.end());
    v.extra = extra;
    v.stable = true;  // `f` outlives the sink
    sink.row(v);
  }
  std::optional<Copy> copy;
  try {
    sink.end(f);
  } catch (const Copy& c) {
    copy = c;
  }
  if (copy) {
    tx.rollback();
    fk_off.reset();
    return store_copy(db, name, sha, size, *copy, r.format);
  }
  tx.commit();
  IngestResult done = sink.result();
  done.format = r.format;
  return done;
}

IngestResult ingest_bytes(store::Store& store, std::string_view bytes, const std::string& name,
                          const IngestOptions& options) {
  IngestResult r;
  r.path = name;
  g_timings = {};
  auto t0 = Clock::now();
  r.sha256 = store::sha256_hex(bytes);
  g_timings.hash_s = seconds_since(t0);
  store::Connection& db = store.db();
  // A binary record is known by its magic, whatever the file is called.
  const bool binary = is_lkj_binary(bytes);
  if (binary) r.format = "lkj-binary";
  if (duplicate_of(db, r.sha256, name, &r)) return r;
  ParseOptions po;
  po.encoding = options.encoding;
  po.km_unit = options.km_unit;
  po.file_name = name;
  // Statement journals of the multi-row INSERT stay in memory.
  db.exec("PRAGMA temp_store=MEMORY");
  for (int attempt = 0;; ++attempt) {
    try {
      // Parse and insert in one pass inside the write transaction: a rejection
      // anywhere rolls the whole file back (nothing written).
      ForeignKeysOff fk_off(db);  // outlives the transaction
      store::Transaction tx(db);
      IngestResult dup;
      if (duplicate_of(db, r.sha256, name, &dup)) {
        dup.format = r.format;
        return dup;
      }
      StoreSink sink(db, name, r.sha256, static_cast<std::int64_t>(bytes.size()),
                     /*rows_in_metres=*/false);
      auto t1 = Clock::now();
      if (binary) {
        r.binary.emplace();
        decode_lkj_binary_stream(bytes, po, sink, &*r.binary);
      } else {
        parse_lkj_stream(bytes, po, sink);
      }
      const double streamed = seconds_since(t1);
      g_timings.insert_s = sink.insert_s();
      g_timings.parse_s = streamed - sink.insert_s();
      auto t2 = Clock::now();
      tx.commit();
      g_timings.commit_s = seconds_since(t2);
      IngestResult done = sink.result();
      done.format = r.format;
      done.binary = r.binary;
      return done;
    } catch (const Copy& c) {  // rolled back
      IngestResult dup = store_copy(db, name, r.sha256, static_cast<std::int64_t>(bytes.size()),
                                    c, r.format);
      dup.binary = r.binary;
      return dup;
    } catch (const KmUnitRedo& redo) {
      if (attempt > 0) throw std::logic_error("ingest: km unit undecided after a forced parse");
      po.km_unit = redo.unit;  // rolled back; parse again with the decided unit
    } catch (const ParseError& e) {
      r.status = IngestStatus::kRejected;
      r.error = e.what();
      r.binary.reset();  // nothing of it was stored
      return r;
    }
  }
}

IngestResult ingest_file(store::Store& store, const std::filesystem::path& path,
                         const IngestOptions& options) {
  const std::string name = path.string();
  auto rejected = [&](const std::string& why) {
    IngestResult r;
    r.path = name;
    r.status = IngestStatus::kRejected;
    r.error = name + ": cannot read: " + why;
    return r;
  };
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return rejected("is a directory");
  // O_NONBLOCK: opening a FIFO must not wait for a writer; only regular files are
  // read (a FIFO, a device such as /dev/zero or a socket is refused as such).
  const int fd = ::open(name.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return rejected(std::strerror(errno));
  struct stat sb{};
  if (::fstat(fd, &sb) != 0) {
    const int err = errno;
    ::close(fd);
    return rejected(std::strerror(err));
  }
  if (!S_ISREG(sb.st_mode)) {
    ::close(fd);
    const char* kind = S_ISFIFO(sb.st_mode)   ? "a FIFO"
                       : S_ISCHR(sb.st_mode)  ? "a character device"
                       : S_ISBLK(sb.st_mode)  ? "a block device"
                       : S_ISSOCK(sb.st_mode) ? "a socket"
                                              : "not a regular file";
    return rejected(std::string("not a regular file (") + kind + "); only regular files are ingested");
  }
  const std::uint64_t limit = options.max_file_bytes;
  auto too_big = [&](std::uint64_t n) {
    return rejected("file is " + std::to_string(n) + " bytes, more than the limit of " +
                    std::to_string(limit) + " bytes (ingest --max-file-mb); nothing was stored");
  };
  if (static_cast<std::uint64_t>(sb.st_size) > limit) {
    ::close(fd);
    return too_big(static_cast<std::uint64_t>(sb.st_size));
  }
  // One read(2) loop straight into an uninitialised buffer (no zero fill, no
  // second copy; huge pages where available: 4 KiB faults on a 100 MB export cost
  // more than hashing it); grows when the file turns out bigger than fstat said.
  std::size_t cap = sb.st_size > 0 ? static_cast<std::size_t>(sb.st_size) + 1
                                   : std::size_t{1} << 16;
  std::unique_ptr<char[]> buf;
  auto allocate = [&](std::size_t n) {
    std::unique_ptr<char[]> b(new char[n]);
    advise_huge_pages(b.get(), n);
    return b;
  };
  buf = allocate(cap);
  std::size_t len = 0;
  for (;;) {
    if (len == cap) {
      std::unique_ptr<char[]> bigger = allocate(cap * 2);
      std::memcpy(bigger.get(), buf.get(), len);
      buf = std::move(bigger);
      cap *= 2;
    }
    const ssize_t n = ::read(fd, buf.get() + len, cap - len);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      return rejected(std::strerror(err));
    }
    if (n == 0) break;
    len += static_cast<std::size_t>(n);
    if (len > limit) {  // grew while being read
      ::close(fd);
      return too_big(len);
    }
  }
  ::close(fd);
  return ingest_bytes(store, std::string_view(buf.get(), len), name, options);
}

std::vector<std::filesystem::path> expand_inputs(const std::vector<std::string>& paths) {
  namespace fs = std::filesystem;
  std::vector<fs::path> out;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (!fs::is_directory(p, ec)) {
      out.emplace_back(p);
      continue;
    }
    std::vector<fs::path> found;
    auto it = fs::recursive_directory_iterator(p, fs::directory_options::none, ec);
    if (ec) throw fs::filesystem_error("cannot walk directory", fs::path(p), ec);
    for (auto end = fs::recursive_directory_iterator(); it != end; it.increment(ec)) {
      if (ec) throw fs::filesystem_error("cannot walk directory", fs::path(p), ec);
      const std::string fn = it->path().filename().string();
      if (!fn.empty() && fn[0] == '.') {
        if (it->is_directory(ec)) it.disable_recursion_pending();
        continue;
      }
      // The generator's ground truth (<stem>.truth.json) sits beside the
      // records it describes: not an export, so a directory walk skips it.
      const bool truth = fn.size() > 11 && fn.compare(fn.size() - 11, 11, ".truth.json") == 0;
      if (!truth && it->is_regular_file(ec)) found.push_back(it->path());
    }
    std::sort(found.begin(), found.end(),
              [](const fs::path& a, const fs::path& b) { return a.string() < b.string(); });
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

}  // namespace ltd::ingest
