#include "service/store/store.h"

#include <algorithm>
#include <charconv>
#include <filesystem>

#include "embedded.h"
#include "service/store/trip_identity.h"

namespace ltd::store {
namespace {

std::vector<Migration> load_migrations() {
  std::vector<Migration> out;
  for (std::string_view path : ltd::embedded::list("schema/")) {
    std::string_view base = path.substr(std::string_view("schema/").size());
    if (base.size() < 4 || base.substr(base.size() - 4) != ".sql") continue;
    int v = 0;
    auto [end, ec] = std::from_chars(base.data(), base.data() + base.size(), v);
    if (ec != std::errc() || end != base.data() + 4 || base.size() < 6 || base[4] != '_')
      throw std::logic_error("embedded migration " + std::string(path) +
                             ": name must be NNNN_name.sql");
    out.push_back(Migration{v, std::string(path), *ltd::embedded::find(path)});
  }
  std::sort(out.begin(), out.end(),
            [](const Migration& a, const Migration& b) { return a.version < b.version; });
  // 1, 2, ... without gaps: a store migrated past a missing number would never
  // get that migration later (user_version is already beyond it).
  for (std::size_t i = 0; i < out.size(); ++i)
    if (out[i].version != static_cast<int>(i) + 1)
      throw std::logic_error("embedded migrations must be numbered 1, 2, ... without gaps or "
                             "duplicates; found " + out[i].path + " at position " +
                             std::to_string(i + 1));
  return out;
}

}  // namespace

const std::vector<Migration>& migrations() {
  static const std::vector<Migration> m = load_migrations();
  return m;
}

int known_schema_version() {
  const auto& m = migrations();
  return m.empty() ? 0 : m.back().version;
}

int user_version(Connection& c) {
  Statement st = c.prepare("PRAGMA user_version");
  if (!st.step()) throw StoreError("PRAGMA user_version returned no row");
  return static_cast<int>(st.int64(0));
}

namespace {
Connection open_connection(const std::string& path, Store::Mode mode) {
  if (mode == Store::Mode::kMustExist && path != ":memory:" && !std::filesystem::exists(path))
    throw StoreError("no store at " + path + " (run `ltdscore ingest` first)");
  return Connection(path);
}

void check_not_newer(int have, const std::string& path) {
  if (have > known_schema_version())
    throw StoreError(path + ": store schema version " + std::to_string(have) +
                     " is newer than this binary knows (" + std::to_string(known_schema_version()) +
                     "); upgrade ltdscore");
}
}  // namespace

Store::Store(const std::string& path, Mode mode) : path_(path), db_(open_connection(path, mode)) {
  // REPLACE conflict resolution deletes rows without firing DELETE triggers
  // unless recursive triggers are on: keep INSERT OR REPLACE from bypassing
  // the append-only triggers.
  db_.exec("PRAGMA recursive_triggers=ON");
  // Under WAL, NORMAL syncs at checkpoints, not at every commit: a committed
  // transaction survives a process crash (kill -9); a power loss may roll back
  // the last commits but never corrupts the file (docs/store.md, Durability).
  db_.exec("PRAGMA synchronous=NORMAL");
  // Truncate the WAL back to 64 MiB after checkpoints of big ingests.
  db_.exec("PRAGMA journal_size_limit=67108864");
  // Migration 0010 hashes the trips stored before it (trip identity by content).
  register_trip_identity_sql(db_);
  int have = user_version(db_);
  check_not_newer(have, path_);
  int prev = 0;  // the version the store must be at before `m`
  for (const Migration& m : migrations()) {
    const int before = prev;
    prev = m.version;
    if (m.version <= have) continue;
    Transaction tx(db_);
    // Another process may have migrated between our read and BEGIN IMMEDIATE.
    int now = user_version(db_);
    check_not_newer(now, path_);
    if (now >= m.version) {
      have = now;
      continue;
    }
    if (now != before)
      throw StoreError(path_ + ": schema version " + std::to_string(now) +
                       " cannot take migration " + m.path);
    try {
      db_.exec(m.sql);
    } catch (const SqliteError& e) {
      throw StoreError(path_ + ": migration " + m.path + " failed: " + e.what());
    }
    db_.exec("PRAGMA user_version=" + std::to_string(m.version));
    tx.commit();
    have = m.version;
  }
}

int Store::schema_version() { return user_version(db_); }

}  // namespace ltd::store
