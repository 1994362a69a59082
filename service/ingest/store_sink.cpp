#include "service/ingest/store_sink.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ingest/encoding.h"
#include "service/ingest/ingest_sql.h"
#include "service/ingest/record_json.h"
#include "util/elapsed.h"

namespace ltd::ingest {
namespace {

// An optional integer of any width: its value, or NULL.
template <class T>
void hash_opt_int(store::TripContentHash& h, const std::optional<T>& x) {
  if (x)
    h.integer(static_cast<std::int64_t>(*x));
  else
    h.null();
}

}  // namespace

StoreSink::StoreSink(store::Connection& db, const std::string& name, const std::string& sha,
                     std::int64_t size, bool rows_in_metres)
    : db_(db), name_(name), sha_(sha), size_(size), rows_in_metres_(rows_in_metres) {}

void StoreSink::begin(const ParsedFile& f) {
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

void StoreSink::row(const RowView& v) {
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

void StoreSink::end(const ParsedFile& f) {
  for (std::size_t k = 0; k < fill_; ++k) insert_one(slots_[k]);
  fill_ = 0;
  if (rows_ == 0) throw ParseError(name_, 1, 1, "", "file has no record rows");
  if (guessed_ && km_unit_ != f.km_unit) throw KmUnitRedo{f.km_unit};
  const analysis::TripHeader& h = f.header;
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

IngestResult StoreSink::result() const {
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

void StoreSink::bind_slot(sqlite3_stmt* st, int b, const Slot& s) const {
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

void StoreSink::hash_slot(const Slot& s) {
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

void StoreSink::hash_header(const analysis::TripHeader& t) {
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

void StoreSink::insert_one(const Slot& s) {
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

void StoreSink::flush_chunk() {
  const auto t0 = util::Clock::now();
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
  insert_s_ += util::seconds_since(t0);
}

}  // namespace ltd::ingest
