// GET /api/v1/quarantine over real HTTP: the trips the data-quality gate keeps
// out of scoring are listed with their reasons and the gate's issues, for
// analysts only; a plausible trip is not listed.
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "service/ingest/ingest_files.h"
#include "service/store/scoring_batch.h"
#include "tests/e2e/loopback_server.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string fixture_text() {
  std::ifstream in(std::string(LTD_SOURCE_DIR) + "/tests/fixtures/lkj/trip_utf8.csv",
                   std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(QuarantineApi, ListsQuarantinedTripsWithReasonsForAnalysts) {
  const fs::path dir = fs::temp_directory_path() / ("ltd_quarantine_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string db = (dir / "s.db").string();
  std::int64_t good = 0, huge = 0;
  {
    ltd::store::Store s(db);
    const std::string text = fixture_text();
    auto a = ltd::ingest::ingest_bytes(s, text, "good.csv");
    ASSERT_EQ(a.status, ltd::ingest::IngestStatus::kIngested) << a.error;
    std::string bad = text;
    const auto p = bad.find("20160吨");
    ASSERT_NE(p, std::string::npos);
    bad.replace(p, std::string("20160吨").size(), "1" + std::string(29, '0') + "吨");  // 总重 = 1e29 t
    auto b = ltd::ingest::ingest_bytes(s, bad, "huge_mass.csv");
    ASSERT_EQ(b.status, ltd::ingest::IngestStatus::kIngested) << b.error;
    good = *a.trip_id;
    huge = *b.trip_id;
    ltd::store::BatchOptions o;
    o.engine_version = "test";
    const auto sum = ltd::store::run_batch(s, o);
    ASSERT_EQ(sum.trips_quarantined, 1);
  }
  const std::string driver_token = "driver-token-0123456789";
  ltd::e2e::LoopbackServer server(
      db, json{{"tokens",
                {{{"name", "d"}, {"role", "driver"}, {"driver_id", "2034"}, {"token", driver_token}},
                 {{"name", "a"}, {"role", "analyst"}, {"token", "analyst-token-0123456789"}}}}});
  httplib::Client c("127.0.0.1", server.port());
  EXPECT_EQ(c.Get("/api/v1/quarantine")->status, 401);
  EXPECT_EQ(c.Get("/api/v1/quarantine", {{"Authorization", "Bearer " + driver_token}})->status,
            403);
  auto r = c.Get("/api/v1/quarantine", {{"Authorization", "Bearer analyst-token-0123456789"}});
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json j = json::parse(r->body);
  EXPECT_EQ(j["total"], 1);
  ASSERT_EQ(j["trips"].size(), 1u);
  const json& t = j["trips"][0];
  EXPECT_EQ(t["trip_id"], huge);
  EXPECT_NE(t["trip_id"], good);
  EXPECT_FALSE(t["reasons"].get<std::string>().empty());
  ASSERT_FALSE(t["issues"].empty());
  EXPECT_TRUE(t["issues"][0].contains("check"));
  EXPECT_TRUE(t["issues"][0].contains("message"));
  EXPECT_FALSE(t["gate_version"].is_null());
  fs::remove_all(dir);
}

}  // namespace
