#include "service/http/context.h"

#include <cstring>
#include <memory>
#include <thread>
#include <vector>

#include "service/http/api_util.h"

namespace ltd::http {

namespace {
// This thread's reader connections (one per store path) with their statement
// caches. Member order: the statements are finalized before the connection.
struct ReaderSlot {
  std::unique_ptr<store::Connection> conn;
  std::unique_ptr<StatementCache> statements;
};
thread_local std::vector<ReaderSlot> t_readers;
// The GenerationWatch connection while this thread runs the watch's read.
thread_local const store::Connection* t_watch_conn = nullptr;
thread_local StatementCache* t_watch_statements = nullptr;
}  // namespace

store::Connection& ApiContext::reader() const {
  for (ReaderSlot& s : t_readers)
    if (s.conn->path() == db_path) return *s.conn;
  ReaderSlot s;
  s.conn = std::make_unique<store::Connection>(db_path, /*read_only=*/true);
  s.statements = std::make_unique<StatementCache>(*s.conn);
  t_readers.push_back(std::move(s));
  return *t_readers.back().conn;
}

StatementCache* statement_cache(const store::Connection& db) {
  if (&db == t_watch_conn) return t_watch_statements;
  for (ReaderSlot& s : t_readers)
    if (s.conn.get() == &db) return s.statements.get();
  return nullptr;
}

namespace {
bool at_least(std::uint32_t a, std::uint32_t b) {  // a >= b modulo 2^32
  return static_cast<std::int32_t>(a - b) >= 0;
}
}  // namespace

GenerationWatch::GenerationWatch() = default;
GenerationWatch::~GenerationWatch() = default;

std::string GenerationWatch::fresh(const std::function<std::string()>& read) {
  // A read in progress now may have begun before this call: the next one is
  // the first that counts.
  const std::uint32_t need = started_.load() + 1;
  auto end_read = [this] {
    running_.store(false);
    ended_.fetch_add(1);
    ended_.notify_all();
  };
  for (;;) {
    const std::uint32_t ended = ended_.load();  // before the checks: no lost wake-up
    if (at_least(finished_.load(), need)) break;
    bool idle = false;
    if (!running_.compare_exchange_strong(idle, true)) {
      ended_.wait(ended);  // until the read in progress ends
      continue;
    }
    const std::uint32_t mine = started_.fetch_add(1) + 1;  // at_least(mine, need)
    std::string v;
    try {
      v = read();
    } catch (...) {
      end_read();  // a waiter takes over
      throw;
    }
    if (v.size() < kWords * 8) {  // else too long to share: the waiters read again
      char buf[kWords * 8] = {};
      std::memcpy(buf, v.data(), v.size());
      seq_.fetch_add(1);
      for (std::size_t i = 0; i < kWords; ++i) {
        std::uint64_t w;
        std::memcpy(&w, buf + 8 * i, 8);
        words_[i].store(w, std::memory_order_relaxed);
      }
      seq_.fetch_add(1);
      finished_.store(mine);  // reads run one at a time: numbers only grow
    }
    end_read();
    return v;
  }
  for (;;) {
    const std::uint32_t s0 = seq_.load();
    if (s0 & 1) {
      std::this_thread::yield();
      continue;
    }
    char buf[kWords * 8];
    for (std::size_t i = 0; i < kWords; ++i) {
      const std::uint64_t w = words_[i].load(std::memory_order_relaxed);
      std::memcpy(buf + 8 * i, &w, 8);
    }
    std::atomic_thread_fence(std::memory_order_acquire);
    if (seq_.load() == s0) return std::string(buf);
  }
}

std::string ApiContext::fresh_generation() const {
  GenerationWatch& w = *generations;
  // A copy of the context pointed at another store shares the watch: its
  // values would be the other store's. Read directly (not shared) then.
  std::call_once(w.path_once, [&] { w.path = db_path; });  // a lock-free check after the first
  if (w.path != db_path) {
    store::Connection& db = reader();
    ReadSnapshot snap(db);
    return projection_generation(db);
  }
  return w.fresh([this, &w] {
    if (!w.connection) {
      w.connection = std::make_unique<store::Connection>(db_path, /*read_only=*/true);
      w.statements = std::make_unique<StatementCache>(*w.connection);
    }
    struct Scope {
      Scope(const store::Connection* c, StatementCache* s) { t_watch_conn = c, t_watch_statements = s; }
      ~Scope() { t_watch_conn = nullptr, t_watch_statements = nullptr; }
    } scope(w.connection.get(), w.statements.get());
    ReadSnapshot snap(*w.connection);
    return projection_generation(*w.connection);
  });
}

Router build_router(const ApiContext& ctx) {
  Router r;
  register_meta_routes(r, ctx);
  register_driver_routes(r, ctx);
  register_trip_routes(r, ctx);
  register_scene_routes(r, ctx);
  register_write_routes(r, ctx);
  register_quality_routes(r, ctx);
  register_line_routes(r, ctx);
  register_check_routes(r, ctx);
  return r;
}

}  // namespace ltd::http
