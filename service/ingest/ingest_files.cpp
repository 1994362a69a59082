#include "service/ingest/ingest_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <memory>

#include "ingest/encoding.h"
#include "util/huge_pages.h"
#include "service/ingest/ingest_sql.h"
#include "service/ingest/store_sink.h"
#include "service/store/sha256.h"
#include "util/elapsed.h"

namespace ltd::ingest {
namespace {

thread_local IngestTimings g_timings;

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
  for (const analysis::RecordRow& row : f.rows) {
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
  auto t0 = util::Clock::now();
  r.sha256 = store::sha256_hex(bytes);
  g_timings.hash_s = util::seconds_since(t0);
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
      auto t1 = util::Clock::now();
      if (binary) {
        r.binary.emplace();
        decode_lkj_binary_stream(bytes, po, sink, &*r.binary);
      } else {
        parse_lkj_stream(bytes, po, sink);
      }
      const double streamed = util::seconds_since(t1);
      g_timings.insert_s = sink.insert_s();
      g_timings.parse_s = streamed - sink.insert_s();
      auto t2 = util::Clock::now();
      tx.commit();
      g_timings.commit_s = util::seconds_since(t2);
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
    util::advise_huge_pages(b.get(), n);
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

}  // namespace ltd::ingest
