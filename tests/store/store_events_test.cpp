// The event tables: typed round trip of a parsed file, append-only triggers,
// CHECK constraints turned into file:line:column rejections that write nothing.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "service/ingest/ingest_files.h"
#include "service/store/store.h"
#include "store_test_util.h"

namespace ltd {
namespace {

using ingest::ParseError;
using ingest::store_parsed;
using store::Store;

const std::string kSha(64, 'a');

TEST(StoreEvents, StoresEveryTypedField) {
  Store s(":memory:");
  auto f = testutil::sample_parsed(5);
  auto r = store_parsed(s, f, "/x/trip.csv", kSha, 1234);
  EXPECT_EQ(r.status, ingest::IngestStatus::kIngested);
  EXPECT_EQ(r.rows, 5);
  ASSERT_TRUE(r.trip_id);
  auto& db = s.db();
  EXPECT_EQ(testutil::dump(db,
                           "SELECT sha256, name, size, encoding, separator, km_unit, columns "
                           "FROM files"),
            kSha +
                "|trip.csv|1234|utf-8|,|m|"
                "[\"序号\",\"时间\",\"事件\",\"公里标\",\"速度\",\"限速\",\"管压\",\"缸压\","
                "\"工况\",\"备注\"]\n");
  EXPECT_EQ(testutil::dump(db,
                           "SELECT train_number, driver_id, driver_name, loco_type, "
                           "loco_number, route, service_kind, loco_role, start_date, "
                           "gross_t, cars, length_units, pipe_standard_kpa, start_ms, "
                           "end_ms, row_count, typeof(gross_t), typeof(cars) FROM trips"),
            "3501|1234|张三|HXD1|0001|12|freight|main|2023-05-06|10500.0|105|120.5|600.0|"
            "1683331200000|1683331204000|5|real|integer\n");
  auto facts = nlohmann::json::parse(testutil::dump(db, "SELECT facts FROM trips"));
  EXPECT_EQ(facts[2][0], "厂家\"标志\"");
  EXPECT_EQ(facts[2][1], "x\ty");
  EXPECT_EQ(testutil::dump(db,
                           "SELECT seq, line, source_seq, time_ms, event_name, event_code, "
                           "km_post_m, speed_kmh, pipe_kpa, handle_state, neutral, "
                           "direction, mode, handle_level, extra IS NULL "
                           "FROM records WHERE seq IN (1, 2) ORDER BY seq"),
            "1|10|1|1683331200000|LKJ开始|∅|100000.0|0.0|600.0|非前牵|0|1|traction|30.0|1\n"
            "2|11|2|1683331201000|速度变化|230|100010.0|2.0|600.0|非前牵|0|1|traction|30.0|1\n");
  auto extra = nlohmann::json::parse(testutil::dump(db, "SELECT extra FROM records WHERE seq=3"));
  EXPECT_EQ(extra["备注"], "a\"b\\c\n");
}

TEST(StoreEvents, UpdateAndDeleteAreRefused) {
  Store s(":memory:");
  store_parsed(s, testutil::sample_parsed(3), "t.csv", kSha, 10);
  auto& db = s.db();
  db.exec(
      "INSERT INTO lines (name, version, sha256, json, imported_at) "
      "VALUES ('L', 1, '" +
      kSha + "', '{}', 'now')");
  db.exec("INSERT INTO line_routes VALUES (1, '12')");
  const char* stmts[] = {
      "UPDATE files SET name = 'x'",
      "DELETE FROM files",
      "UPDATE trips SET driver_id = 'x'",
      "DELETE FROM trips WHERE id = 1",
      "UPDATE records SET speed_kmh = 1 WHERE seq = 2",
      "DELETE FROM records",
      "DELETE FROM records WHERE seq = 1",
      "UPDATE lines SET json = '[]'",
      "DELETE FROM lines",
      "UPDATE line_routes SET route = '13'",
      "DELETE FROM line_routes",
      // REPLACE deletes the conflicting row: the DELETE trigger must fire.
      "INSERT OR REPLACE INTO records (trip_id, seq, line, time_ms, event_name) "
      "VALUES (1, 1, 1, 0, 'x')",
      "INSERT INTO records (trip_id, seq, line, time_ms, event_name) VALUES (1, 1, 1, 0, 'x') "
      "ON CONFLICT DO UPDATE SET event_name = 'y'",
  };
  const std::string before = testutil::dump(db, "SELECT * FROM records") +
                             testutil::dump(db, "SELECT * FROM trips") +
                             testutil::dump(db, "SELECT * FROM files");
  for (const char* sql : stmts) {
    try {
      db.exec(sql);
      ADD_FAILURE() << "accepted: " << sql;
    } catch (const store::SqliteError& e) {
      EXPECT_NE(std::string(e.what()).find("events are append-only"), std::string::npos)
          << sql << " -> " << e.what();
    }
  }
  EXPECT_EQ(testutil::dump(db, "SELECT * FROM records") +
                testutil::dump(db, "SELECT * FROM trips") +
                testutil::dump(db, "SELECT * FROM files"),
            before);
}

TEST(StoreEvents, ForeignKeysAreEnforced) {
  Store s(":memory:");
  EXPECT_THROW(s.db().exec("INSERT INTO records (trip_id, seq, line, time_ms, event_name) "
                           "VALUES (99, 1, 1, 0, 'x')"),
               store::SqliteError);
}

TEST(StoreEvents, RecordChecksRefuseTheSameValuesWithoutPerRowBtrees) {
  // Migration 0005 rewrote direction / mode's IN lists; same values refused.
  Store s(":memory:");
  store_parsed(s, testutil::sample_parsed(3), "t.csv", kSha, 10);
  int seq = 100;
  auto insert = [&](const std::string& cols, const std::string& vals) {
    s.db().exec("INSERT INTO records (trip_id, seq, line, time_ms, event_name" + cols +
                ") VALUES (1, " + std::to_string(seq++) + ", 1, 0, 'x'" + vals + ")");
  };
  for (const char* bad : {"2", "-2", "5"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(insert(", direction", std::string(", ") + bad), store::SqliteError);
  }
  for (const char* bad : {"'Idle'", "'x'", "''"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(insert(", mode", std::string(", ") + bad), store::SqliteError);
  }
  EXPECT_THROW(insert(", neutral", ", 2"), store::SqliteError);
  insert(", direction, mode, neutral", ", -1, 'brake', 1");
  s.db().exec("INSERT INTO records (trip_id, seq, line, time_ms, event_name, direction, mode) "
              "VALUES (1, 201, 1, 0, 'x', 0, 'idle'), (1, 202, 1, 0, 'x', 1, 'traction'), "
              "(1, 203, 1, 0, 'x', NULL, NULL)");
  EXPECT_EQ(testutil::count(s.db(), "records"), 3 + 4);
  // No ephemeral table is built per row any more.
  store::Statement plan = s.db().prepare(
      "EXPLAIN INSERT INTO records (trip_id, seq, line, time_ms, event_name, direction, mode) "
      "VALUES (1, 300, 1, 0, 'x', ?1, ?2)");
  int ephemeral = 0;
  while (plan.step()) ephemeral += plan.text(1) == "OpenEphemeral";
  EXPECT_EQ(ephemeral, 0);
}

TEST(StoreEvents, ConstraintViolationIsARejectionAtTheRowAndWritesNothing) {
  Store s(":memory:");
  auto f = testutil::sample_parsed(5);
  f.rows[3].speed_kmh = -5;  // CHECK (speed_kmh BETWEEN 0 AND 400)
  try {
    store_parsed(s, f, "dir/t.csv", kSha, 10);
    FAIL() << "stored a negative speed";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line, 13);
    // The column is the one the refused store column was read from (速度 -> speed_kmh).
    EXPECT_EQ(e.column, 5) << e.what();
    EXPECT_EQ(e.field, "速度") << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("dir/t.csv:13:5: 速度: store refused row: ", 0), 0u)
        << e.what();
  }
  EXPECT_EQ(testutil::count(s.db(), "files"), 0);
  EXPECT_EQ(testutil::count(s.db(), "trips"), 0);
  EXPECT_EQ(testutil::count(s.db(), "records"), 0);
}

TEST(StoreEvents, ConstraintViolationInsideAMultiRowBatchNamesTheRow) {
  Store s(":memory:");
  auto f = testutil::sample_parsed(2500);  // 2 full 1024-row batches + a tail
  f.rows[1400].pipe_kpa = 5000;            // CHECK (pipe_kpa BETWEEN 0 AND 1500)
  try {
    store_parsed(s, f, "t.csv", kSha, 10);
    FAIL() << "stored 5000 kPa";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line, f.rows[1400].line) << e.what();
    EXPECT_EQ(e.field, "管压") << e.what();
  }
  EXPECT_EQ(testutil::count(s.db(), "records"), 0);
  EXPECT_EQ(testutil::count(s.db(), "files"), 0);
  auto ok = testutil::sample_parsed(2500);
  EXPECT_EQ(store_parsed(s, ok, "t.csv", kSha, 10).rows, 2500);
  EXPECT_EQ(testutil::dump(s.db(), "SELECT count(*), min(seq), max(seq), max(line) FROM records"),
            "2500|1|2500|2509\n");
}

TEST(StoreEvents, PipelineInvariantsRejectBeforeWriting) {
  Store s(":memory:");
  auto f = testutil::sample_parsed(5);
  f.rows[4].time_ms = f.rows[3].time_ms - ingest::kMaxClockBackstepMs - 1000;
  try {
    store_parsed(s, f, "t.csv", kSha, 10);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("t.csv:14:2: 时间: time goes backwards", 0), 0u)
        << e.what();
  }
  auto empty = testutil::sample_parsed(0);
  EXPECT_THROW(store_parsed(s, empty, "t.csv", kSha, 10), ParseError);
  EXPECT_EQ(testutil::count(s.db(), "files"), 0);
}

TEST(StoreEvents, SameShaIsDuplicateUnderTheWriteLock) {
  Store s(":memory:");
  auto f = testutil::sample_parsed(4);
  auto a = store_parsed(s, f, "a.csv", kSha, 10);
  auto b = store_parsed(s, f, "b.csv", kSha, 10);
  EXPECT_EQ(b.status, ingest::IngestStatus::kDuplicate);
  EXPECT_EQ(b.trip_id, a.trip_id);
  EXPECT_EQ(b.rows, 4);
  EXPECT_EQ(testutil::count(s.db(), "records"), 4);
}

}  // namespace
}  // namespace ltd
