// The ingest / trips / line commands through the real binary: JSON shapes,
// exit codes, messages on stderr.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/store/store_proc_util.h"

namespace ltd {
namespace {

using nlohmann::json;
using testutil::run;
const std::string kFix = std::string(LTD_SOURCE_DIR) + "/tests/fixtures/lkj/";

TEST(StoreCli, IngestJsonReportAndExitCodes) {
  testutil::TempDir dir;
  const std::string db = dir.file("s.db");
  std::string bad = testutil::read_all(kFix + "trip_utf8.csv");
  bad.replace(bad.find(",600,300,600,600,0,600"), 4, ",6x0");  // 管压 of line 24
  testutil::write_all(dir.file("bad.csv"), bad);
  auto r = run({LTDSCORE_BIN, "ingest", kFix + "trip_utf8.csv", dir.file("bad.csv"),
                kFix + "trip_gbk.txt", "--db", db, "--json"});
  EXPECT_EQ(r.exit_code, 1) << r.err;  // one rejected, the others went on
  json j = json::parse(r.out);
  ASSERT_EQ(j["files"].size(), 3u);
  EXPECT_EQ(j["files"][0]["status"], "ingested");
  EXPECT_EQ(j["files"][0]["rows"], 55);
  EXPECT_TRUE(j["files"][0]["trip_id"].is_number());
  EXPECT_TRUE(j["files"][0]["error"].is_null());
  EXPECT_EQ(j["files"][1]["status"], "rejected");
  EXPECT_EQ(j["files"][1]["path"], dir.file("bad.csv"));
  EXPECT_EQ(j["files"][1]["error"].get<std::string>().rfind(dir.file("bad.csv") + ":24:14: ", 0),
            0u)
      << j["files"][1]["error"];
  EXPECT_TRUE(j["files"][1]["trip_id"].is_null());
  // The GBK text is the same trip re-encoded: kept as a file, reported as a
  // duplicate of trip 1 (docs/store.md "Trip identity").
  EXPECT_EQ(j["files"][2]["status"], "duplicate");
  EXPECT_EQ(j["files"][2]["duplicate_of"], "trip");
  EXPECT_EQ(j["files"][2]["duplicate_rule"], "content");
  EXPECT_EQ(j["files"][2]["duplicate_of_trip"], j["files"][0]["trip_id"]);
  EXPECT_EQ(j["files"][2]["rows"], 55);
  EXPECT_EQ(j["totals"], json::parse(R"({"ingested":1,"duplicate":1,"duplicate_trip":1,"rejected":1,"rows":55,"warnings":0,"binary":0,"unknown_records":0})"));
  EXPECT_NE(r.err.find(dir.file("bad.csv") + ":24:14: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("[3/3]"), std::string::npos) << "progress on stderr: " << r.err;

  auto again = run({LTDSCORE_BIN, "ingest", kFix + "trip_utf8.csv", "--db", db, "--json"});
  EXPECT_EQ(again.exit_code, 0);
  EXPECT_EQ(json::parse(again.out)["totals"],
            json::parse(R"({"ingested":0,"duplicate":1,"duplicate_trip":0,"rejected":0,"rows":0,"warnings":0,"binary":0,"unknown_records":0})"));

  auto trips = run({LTDSCORE_BIN, "trips", "--db", db, "--json"});
  ASSERT_EQ(trips.exit_code, 0) << trips.err;
  json t = json::parse(trips.out)["trips"];
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0]["train_number"], "3501");
  EXPECT_EQ(t[0]["driver_id"], "2034");
  EXPECT_EQ(t[0]["row_count"], 55);
  EXPECT_EQ(t[0]["start"], "2016-12-14 08:00:00");
  EXPECT_EQ(t[0]["file_name"], "trip_utf8.csv");
  ASSERT_EQ(t[0]["copies"].size(), 1u);
  EXPECT_EQ(t[0]["copies"][0]["file_name"], "trip_gbk.txt");
  EXPECT_EQ(t[0]["copies"][0]["rule"], "content");
  EXPECT_TRUE(t[0]["duplicate_of"].is_null());
  auto table = run({LTDSCORE_BIN, "trips", "--db", db});
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("1 trips"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("trip 1 also in trip_gbk.txt (same content)"), std::string::npos)
      << table.out;
  EXPECT_NE(table.out.find("王建国"), std::string::npos) << table.out;
}

TEST(StoreCli, UsageAndStoreFailures) {
  testutil::TempDir dir;
  EXPECT_EQ(run({LTDSCORE_BIN, "ingest", kFix + "trip_utf8.csv"}).exit_code, 2);  // no --db
  EXPECT_EQ(run({LTDSCORE_BIN, "ingest", "--help"}).exit_code, 0);
  EXPECT_EQ(run({LTDSCORE_BIN, "trips", "--db", dir.file("none.db")}).exit_code, 3);
  EXPECT_FALSE(std::filesystem::exists(dir.file("none.db")));
  // A store from a newer binary is refused, not migrated.
  const std::string db = dir.file("s.db");
  ASSERT_EQ(run({LTDSCORE_BIN, "ingest", kFix + "trip_utf8.csv", "--db", db}).exit_code, 0);
  {
    store::Connection c(db);
    c.exec("PRAGMA user_version=999");
  }
  auto r = run({LTDSCORE_BIN, "ingest", kFix + "trip_gbk.txt", "--db", db});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("newer than this binary"), std::string::npos) << r.err;
}

TEST(StoreCli, LineImportVersionsAndErrors) {
  testutil::TempDir dir;
  const std::string db = dir.file("s.db"), line = dir.file("l.json");
  json j = json::parse(R"({"name": "L1", "km_direction": "decreasing", "routes": ["12"],
      "grades": [{"from_km": 0, "to_km": 5, "permille": 3}],
      "points": [{"km": 1, "name": "A", "kind": "station"}]})");
  testutil::write_all(line, j.dump());
  auto a = run({LTDSCORE_BIN, "line", "import", line, "--db", db, "--json"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(json::parse(a.out)["version"], 1);
  EXPECT_EQ(json::parse(a.out)["status"], "imported");
  auto dup = run({LTDSCORE_BIN, "line", "import", line, "--db", db, "--json"});
  EXPECT_EQ(json::parse(dup.out)["status"], "duplicate");
  auto renamed = run({LTDSCORE_BIN, "line", "import", line, "--db", db, "--name", "L2", "--json"});
  EXPECT_EQ(json::parse(renamed.out)["name"], "L2");
  j["grades"][0]["permille"] = 4;
  testutil::write_all(line, j.dump());
  auto b = run({LTDSCORE_BIN, "line", "import", line, "--db", db, "--json"});
  EXPECT_EQ(json::parse(b.out)["version"], 2);
  auto ls = run({LTDSCORE_BIN, "line", "list", "--db", db, "--json"});
  json l = json::parse(ls.out)["lines"];
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0]["name"], "L1");
  EXPECT_EQ(l[0]["version"], 2);
  j["grades"][0]["to_km"] = -1;
  testutil::write_all(line, j.dump());
  auto bad = run({LTDSCORE_BIN, "line", "import", line, "--db", db});
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find(line + ": grades[0].to_km: must be greater than from_km"),
            std::string::npos)
      << bad.err;
  EXPECT_EQ(run({LTDSCORE_BIN, "line", "--db", db}).exit_code, 2);
}

}  // namespace
}  // namespace ltd
