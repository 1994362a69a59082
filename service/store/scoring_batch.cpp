#include "service/store/scoring_batch.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <charconv>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

#include "service/store/analysis_store.h"
#include "service/store/sha256.h"
#include "util/elapsed.h"
#include "util/parallel_for.h"

namespace ltd::store {
namespace {

using util::Clock;
using util::seconds_since;

// A flock() on a lock file next to the store: released by the kernel when the
// process dies, so a killed batch never blocks the next one. `busy` is the
// message when another batch holds it.
class LockFile {
 public:
  LockFile(const std::string& path, bool exclusive, const std::string& busy) {
    fd_ = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd_ < 0) throw StoreError("cannot open lock file " + path + ": " + std::strerror(errno));
    if (::flock(fd_, (exclusive ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0) {
      const int err = errno;
      ::close(fd_);
      fd_ = -1;
      if (err == EWOULDBLOCK) throw StoreError(busy + " (lock " + path + ")");
      throw StoreError("cannot lock " + path + ": " + std::strerror(err));
    }
  }
  ~LockFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  LockFile(const LockFile&) = delete;
  LockFile& operator=(const LockFile&) = delete;

 private:
  int fd_ = -1;
};

std::string lock_path(const Store& store, const BatchOptions& o) {
  std::string p = store.path();
  p += ".score";
  if (o.shard_count > 1) {
    p += '-';
    p += std::to_string(o.shard_index);
    p += '-';
    p += std::to_string(o.shard_count);
  }
  p += ".lock";
  return p;
}

void bind_shard(Statement& st, int i, const std::string& shard) {
  if (shard.empty())
    st.bind_null(i);
  else
    st.bind(i, shard);
}

// Outcomes from the workers to the writer; bounded so a slow writer throttles them.
class OutcomeQueue {
 public:
  explicit OutcomeQueue(std::size_t capacity) : capacity_(capacity) {}
  void push(TripOutcome o) {
    std::unique_lock lk(m_);
    not_full_.wait(lk, [&] { return q_.size() < capacity_ || closed_; });
    if (closed_) return;
    q_.push_back(std::move(o));
    not_empty_.notify_one();
  }
  // False when every producer finished and the queue is empty.
  bool pop(TripOutcome& out) {
    std::unique_lock lk(m_);
    not_empty_.wait(lk, [&] { return !q_.empty() || producers_ == 0 || closed_; });
    if (q_.empty()) return false;
    out = std::move(q_.front());
    q_.pop_front();
    not_full_.notify_one();
    return true;
  }
  void set_producers(int n) { producers_ = n; }
  void producer_done() {
    std::lock_guard lk(m_);
    --producers_;
    not_empty_.notify_all();
  }
  void close() {  // writer gives up: unblock everyone
    std::lock_guard lk(m_);
    closed_ = true;
    not_full_.notify_all();
    not_empty_.notify_all();
  }

 private:
  std::mutex m_;
  std::condition_variable not_full_, not_empty_;
  std::deque<TripOutcome> q_;
  std::size_t capacity_;
  int producers_ = 0;
  bool closed_ = false;
};

struct RunChoice {
  std::optional<std::int64_t> resume_id;
  std::int64_t abandoned = 0;
};

// With the shard lock held, every run of this shard still marked running was
// left by a dead batch: continue the latest one of the same kind and
// parameters, mark the others failed.
RunChoice choose_run(Connection& db, const std::string& kind, const std::string& hash,
                     const std::string& shard) {
  RunChoice c;
  std::vector<std::pair<std::int64_t, bool>> dead;
  {
    Statement st = db.prepare(
        "SELECT id, kind = ?2 AND parameter_hash = ?3 FROM analysis_runs "
        "WHERE status = 'running' AND shard IS ?1 ORDER BY id DESC");
    bind_shard(st, 1, shard);
    st.bind(2, kind).bind(3, hash);
    while (st.step()) dead.emplace_back(st.int64(0), st.int64(1) != 0);
  }
  Transaction tx(db);
  for (const auto& [id, same] : dead) {
    if (same && !c.resume_id) {
      c.resume_id = id;
      continue;
    }
    Statement up = db.prepare(
        "UPDATE analysis_runs SET status = 'failed', finished_at = ?2, note = ?3 WHERE id = ?1");
    up.bind(1, id).bind(2, utc_now());
    up.bind(3, "abandoned: its batch died and a batch with other parameters or kind followed");
    up.run();
    ++c.abandoned;
  }
  tx.commit();
  return c;
}

std::vector<std::int64_t> trips_to_do(Connection& db, const BatchOptions& o,
                                      const std::string& hash,
                                      std::optional<std::int64_t> resume_id) {
  std::string sql =
      "SELECT t.id FROM trips t WHERE (t.id % ?1) = ?2 "
      "AND (?3 IS NULL OR coalesce(t.start_date, date(t.start_ms / 1000, 'unixepoch')) >= ?3) "
      "AND NOT EXISTS (SELECT 1 FROM trip_analyses ta WHERE ta.trip_id = t.id "
      "AND ta.run_id = ?5) "
      // A trip that repeats an earlier trip's content (stored before schema 0010,
      // docs/store.md "Trip identity") is not analysed again.
      "AND NOT EXISTS (SELECT 1 FROM trip_contents c JOIN trip_contents o ON o.sha256 = c.sha256 "
      "WHERE c.trip_id = t.id AND o.trip_id < t.id) ";
  if (!o.rebuild)
    sql +=
        "AND NOT EXISTS (SELECT 1 FROM trip_analyses ta JOIN analysis_runs r ON r.id = ta.run_id "
        "WHERE ta.trip_id = t.id AND r.status = 'complete' AND r.parameter_hash = ?4) ";
  sql += "ORDER BY t.id";
  Statement st = db.prepare(sql);
  st.bind(1, o.shard_count).bind(2, o.shard_index);
  if (o.since.empty())
    st.bind_null(3);
  else
    st.bind(3, o.since);
  if (!o.rebuild) st.bind(4, hash);
  st.bind(5, resume_id.value_or(-1));
  std::vector<std::int64_t> ids;
  while (st.step()) ids.push_back(st.int64(0));
  return ids;
}

std::int64_t rows_in_run(Connection& db, std::int64_t run_id, const char* status) {
  Statement st = db.prepare(
      "SELECT count(*) FROM trip_analyses WHERE run_id = ?1 AND (?2 IS NULL OR status = ?2)");
  st.bind(1, run_id);
  if (status)
    st.bind(2, status);
  else
    st.bind_null(2);
  st.step();
  return st.int64(0);
}

void do_refresh(Connection& db, const BatchOptions& o, BatchSummary& s) {
  const auto t0 = Clock::now();
  RefreshResult r = refresh_scores(db, o.custom_profiles);
  s.timings.refresh_s = seconds_since(t0);
  s.refreshed = r.refreshed;
  s.refresh_id = r.refresh_id;
  s.scores = r.scores;
  s.profiles = r.profiles;
}

}  // namespace

std::pair<int, int> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  int i = -1, n = 0;
  auto num = [](std::string_view s, int& v) {
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && p == s.data() + s.size() && !s.empty();
  };
  if (slash == std::string::npos || !num(std::string_view(text).substr(0, slash), i) ||
      !num(std::string_view(text).substr(slash + 1), n) || n < 1 || i < 0 || i >= n)
    throw std::invalid_argument("--shard must be I/N with 0 <= I < N, got \"" + text + "\"");
  return {i, n};
}

BatchSummary run_batch(Store& store, const BatchOptions& o) {
  const auto wall0 = Clock::now();
  if (o.jobs < 1) throw std::invalid_argument("jobs must be >= 1");
  if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count)
    throw std::invalid_argument("bad shard");
  // The whole-store lock DB.score.lock: an unsharded batch holds it exclusively,
  // every shard shared, so shards run side by side but never beside an
  // unsharded batch (both would analyse the same trips). A shard also holds its
  // own DB.score-I-N.lock exclusively.
  const bool sharded = o.shard_count > 1;
  LockFile whole(store.path() + ".score.lock", !sharded,
                 sharded ? "an unsharded `ltdscore score` is running; a shard cannot run beside it"
                         : "another `ltdscore score` is running (unsharded or a shard)");
  std::optional<LockFile> shard_lock;
  if (sharded)
    shard_lock.emplace(lock_path(store, o), true,
                       "another `ltdscore score` of this shard is running");
  Connection& db = store.db();
  BatchSummary s;
  if (o.shard_count > 1)
    s.shard = std::to_string(o.shard_index) + "/" + std::to_string(o.shard_count);
  const nlohmann::json params =
      analysis_parameters(db, o.engine_version, o.analysis, o.context);
  s.parameter_hash = sha256_hex(params.dump());
  if (o.refresh_only) {
    do_refresh(db, o, s);
    s.timings.wall_s = seconds_since(wall0);
    return s;
  }
  const std::string kind = o.rebuild ? "rebuild" : "score";
  const RunChoice choice = choose_run(db, kind, s.parameter_hash, s.shard);
  s.abandoned_runs = choice.abandoned;
  const std::vector<std::int64_t> todo = trips_to_do(db, o, s.parameter_hash, choice.resume_id);

  if (todo.empty() && !choice.resume_id) {
    if (o.refresh && (scores_stale(db) || !o.custom_profiles.empty())) do_refresh(db, o, s);
    s.timings.wall_s = seconds_since(wall0);
    return s;
  }
  std::int64_t run_id = 0, already = 0;
  {
    Transaction tx(db);
    if (choice.resume_id) {
      run_id = *choice.resume_id;
      already = rows_in_run(db, run_id, nullptr);
      Statement up = db.prepare(
          "UPDATE analysis_runs SET resumed = resumed + 1, trips_total = ?2 WHERE id = ?1");
      up.bind(1, run_id).bind(2, already + static_cast<std::int64_t>(todo.size()));
      up.run();
      s.resumed = true;
    } else {
      nlohmann::json opts = params;
      opts["since"] = o.since.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.since);
      opts["jobs"] = o.jobs;
      Statement ins = db.prepare(
          "INSERT INTO analysis_runs (kind, engine_version, parameter_hash, started_at, status, "
          "trips_total, shard, options) VALUES (?1, ?2, ?3, ?4, 'running', ?5, ?6, ?7)");
      ins.bind(1, kind).bind(2, canonical_engine_version(o.engine_version)).bind(3, s.parameter_hash).bind(4, utc_now());
      ins.bind(5, static_cast<std::int64_t>(todo.size()));
      bind_shard(ins, 6, s.shard);
      ins.bind(7, opts.dump());
      ins.run();
      run_id = db.last_insert_rowid();
    }
    tx.commit();
  }
  s.run_id = run_id;
  s.trips_total = already + static_cast<std::int64_t>(todo.size());

  // Workers: load + analyse; the writer (this thread) commits. The workers run
  // on their own threads (util::parallel_for on `pool`) while this one writes.
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(todo.size())));
  OutcomeQueue queue(static_cast<std::size_t>(2 * jobs + 2));
  queue.set_producers(todo.empty() ? 0 : jobs);  // parallel_for starts no worker for none
  std::atomic<bool> stop{false};
  std::exception_ptr worker_error;  // the first worker failure; read after pool.join()
  const std::string path = store.path();
  // One read-only connection per worker: opened at its first trip, closed on its
  // thread when it stops.
  std::vector<std::optional<Connection>> conns(static_cast<std::size_t>(jobs));
  std::thread pool([&] {
    try {
      util::parallel_for(
          todo.size(), static_cast<std::size_t>(jobs),
          [&](std::size_t i, std::size_t w) {
            if (stop) return;
            if (!conns[w]) conns[w].emplace(path, /*read_only=*/true);
            TripOutcome out = analyze_stored_trip(*conns[w], todo[i], o.context, o.analysis);
            if (o.trip_delay_ms > 0)
              std::this_thread::sleep_for(std::chrono::milliseconds(o.trip_delay_ms));
            queue.push(std::move(out));
          },
          [&](std::size_t w) {
            conns[w].reset();
            queue.producer_done();
          });
    } catch (...) {
      worker_error = std::current_exception();
    }
  });
  auto join_all = [&] {
    stop = true;
    queue.close();
    if (pool.joinable()) pool.join();
  };
  try {
    TripOutcome out;
    while (queue.pop(out)) {
      const auto t0 = Clock::now();
      write_trip_outcome(db, run_id, out);
      s.timings.write_s += seconds_since(t0);
      ++s.trips_done;
      if (out.ok) {
        ++s.trips_ok;
        if (out.line_name.empty()) ++s.trips_without_line;
      } else if (!out.quarantine.empty()) {
        ++s.trips_quarantined;
        s.quarantined.emplace_back(out.trip_id, quarantine_reasons(out.error));
      } else {
        ++s.trips_failed;
        s.failures.emplace_back(out.trip_id, out.error);
      }
      s.timings.load_s += out.load_s;
      s.timings.context_s += out.context_s;
      s.timings.analysis_s += out.analysis_s;
      s.timings.reconstruction_s += out.reconstruction_s;
      s.timings.serialize_s += out.serialize_s;
      if (o.progress)
        o.progress(already + s.trips_done, s.trips_total, s.trips_failed, seconds_since(wall0));
      if (o.stop_after > 0 && s.trips_done >= o.stop_after) break;
    }
  } catch (...) {
    join_all();
    throw;
  }
  join_all();
  if (worker_error) std::rethrow_exception(worker_error);
  if (o.stop_after > 0 && s.trips_done >= o.stop_after &&
      already + s.trips_done < s.trips_total) {
    s.run_trips_failed = rows_in_run(db, run_id, "failed");
    s.timings.wall_s = seconds_since(wall0);
    return s;  // left running, as a killed batch would
  }
  {
    Transaction tx(db);
    Statement up = db.prepare(
        "UPDATE analysis_runs SET status = 'complete', finished_at = ?2, trips_total = ?3 "
        "WHERE id = ?1");
    up.bind(1, run_id).bind(2, utc_now()).bind(3, rows_in_run(db, run_id, nullptr));
    up.run();
    tx.commit();
  }
  s.complete = true;
  s.run_trips_failed = rows_in_run(db, run_id, "failed");
  if (o.refresh) do_refresh(db, o, s);
  s.timings.wall_s = seconds_since(wall0);
  return s;
}

}  // namespace ltd::store
