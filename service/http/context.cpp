#include "service/http/context.h"

#include <memory>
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
  for (ReaderSlot& s : t_readers)
    if (s.conn.get() == &db) return s.statements.get();
  return nullptr;
}

Router build_router(const ApiContext& ctx) {
  Router r;
  register_meta_routes(r, ctx);
  register_driver_routes(r, ctx);
  register_trip_routes(r, ctx);
  register_scene_routes(r, ctx);
  register_write_routes(r, ctx);
  return r;
}

}  // namespace ltd::http
