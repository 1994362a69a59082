// Migrations: applied on a new file, idempotent on reopen, user_version set,
// newer-than-known stores refused.
#include <gtest/gtest.h>

#include "service/store/store.h"
#include "store_test_util.h"

namespace ltd {
namespace {

using store::Store;

TEST(StoreMigrations, EmbeddedAndNumberedFromOne) {
  const auto& m = store::migrations();
  ASSERT_FALSE(m.empty());
  // Increasing from 1 without duplicates (numbers reserved for other lines of
  // work may be missing on a branch).
  EXPECT_EQ(m.front().version, 1);
  for (std::size_t i = 1; i < m.size(); ++i) EXPECT_GT(m[i].version, m[i - 1].version);
  EXPECT_EQ(m.front().path, "schema/0001_events.sql");
  EXPECT_EQ(store::known_schema_version(), m.back().version);
}

TEST(StoreMigrations, NewFileGetsSchemaWalAndForeignKeys) {
  testutil::TempDir dir;
  Store s(dir.file("a.db"));
  EXPECT_EQ(s.schema_version(), store::known_schema_version());
  EXPECT_EQ(testutil::dump(s.db(), "PRAGMA journal_mode"), "wal\n");
  EXPECT_EQ(testutil::dump(s.db(), "PRAGMA foreign_keys"), "1\n");
  // The event tables of 0001 (later migrations add projections).
  EXPECT_EQ(testutil::dump(s.db(), "SELECT name FROM sqlite_schema WHERE type = 'table' AND name "
                                   "IN ('files', 'trips', 'records', 'lines', 'line_routes') "
                                   "ORDER BY name"),
            "files\nline_routes\nlines\nrecords\ntrips\n");
  EXPECT_EQ(testutil::dump(s.db(), "SELECT count(*) FROM sqlite_schema WHERE type = 'trigger' AND "
                                   "sql LIKE '%events are append-only%' AND tbl_name IN ('files', "
                                   "'trips', 'records', 'lines', 'line_routes')"),
            "10\n");
  EXPECT_EQ(testutil::dump(s.db(), "PRAGMA integrity_check"), "ok\n");
}

TEST(StoreMigrations, ReopenIsIdempotent) {
  testutil::TempDir dir;
  const std::string db = dir.file("a.db");
  std::string schema1;
  {
    Store s(db);
    schema1 = testutil::dump(s.db(), "SELECT type, name, sql FROM sqlite_schema ORDER BY name");
  }
  const std::string bytes1 = testutil::store_bytes_hash(db);
  {
    Store s(db);
    EXPECT_EQ(s.schema_version(), store::known_schema_version());
    EXPECT_EQ(testutil::dump(s.db(), "SELECT type, name, sql FROM sqlite_schema ORDER BY name"),
              schema1);
  }
  EXPECT_EQ(testutil::store_bytes_hash(db), bytes1) << "reopening must not write";
}

TEST(StoreMigrations, NewerStoreIsRefused) {
  testutil::TempDir dir;
  const std::string db = dir.file("a.db");
  { Store s(db); }
  {
    store::Connection c(db);
    c.exec("PRAGMA user_version=" + std::to_string(store::known_schema_version() + 1));
  }
  try {
    Store s(db);
    FAIL() << "opened a store newer than the binary";
  } catch (const store::StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("newer than this binary"), std::string::npos) << e.what();
  }
}

TEST(StoreMigrations, PartialSchemaIsNotReapplied) {
  // A file at version 0 that already has a `files` table (not ours): the
  // migration fails in its transaction and leaves the file as it was.
  testutil::TempDir dir;
  const std::string db = dir.file("a.db");
  {
    store::Connection c(db);
    c.exec("CREATE TABLE files (x)");
  }
  EXPECT_THROW(Store s(db), store::StoreError);
  store::Connection c(db);
  EXPECT_EQ(store::user_version(c), 0);
  EXPECT_EQ(testutil::dump(c, "SELECT name FROM sqlite_schema ORDER BY name"), "files\n");
}

TEST(StoreMigrations, MustExistModeDoesNotCreate) {
  testutil::TempDir dir;
  EXPECT_THROW(Store s(dir.file("missing.db"), Store::Mode::kMustExist), store::StoreError);
  EXPECT_FALSE(std::filesystem::exists(dir.file("missing.db")));
}

}  // namespace
}  // namespace ltd
