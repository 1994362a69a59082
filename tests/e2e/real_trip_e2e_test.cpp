// The shared real export end to end over HTTP: ingested into a store of its
// own, scored with no line profile for its route, served on loopback. The trip
// is listed, its detail says why there are no forces, and its timeline series
// and whole-trip key points are there (tests/e2e/README.md).
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <filesystem>

#include "service/ingest/ingest_files.h"
#include "service/store/scoring_batch.h"
#include "service/store/store.h"
#include "tests/analysis/real_lkj.h"
#include "tests/e2e/loopback_server.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class RealTripE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!fs::exists(ltd::testing::real_trip_csv())) return;  // each test skips
    dir_ = fs::temp_directory_path() / ("ltd_real_e2e_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const std::string db = (dir_ / "store.db").string();
    {
      ltd::store::Store s(db);
      const auto r = ltd::ingest::ingest_file(s, ltd::testing::real_trip_csv());
      ASSERT_EQ(r.status, ltd::ingest::IngestStatus::kIngested) << r.error;
      trip_id_ = *r.trip_id;
      ltd::store::BatchOptions b;
      b.engine_version = "test";
      summary_ = ltd::store::run_batch(s, b);
    }
    server_ = new ltd::e2e::LoopbackServer(db, json{{"anonymous_role", "analyst"}});
    port_ = server_->port();
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  void SetUp() override { LTD_REQUIRE_REAL_TRIP(); }
  static json get_json(const std::string& path) {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(30, 0);
    auto r = c.Get(path.c_str());
    EXPECT_TRUE(r) << path;
    if (!r) return {};
    EXPECT_EQ(r->status, 200) << path << ": " << r->body.substr(0, 300);
    return json::parse(r->body, nullptr, false);
  }
  static std::string trip_path() { return "/api/v1/trips/" + std::to_string(trip_id_); }

  static inline fs::path dir_;
  static inline std::int64_t trip_id_ = 0;
  static inline ltd::store::BatchSummary summary_;
  static inline ltd::e2e::LoopbackServer* server_ = nullptr;
  static inline int port_ = 0;
};

TEST_F(RealTripE2E, ScoredWithoutALineProfile) {
  EXPECT_TRUE(summary_.complete);
  EXPECT_EQ(summary_.trips_ok, 1);
  EXPECT_EQ(summary_.trips_failed, 0);
  const json list = get_json("/api/v1/trips");
  ASSERT_EQ(list["total"], 1);
  EXPECT_EQ(list["items"][0]["trip_id"], trip_id_);
  EXPECT_EQ(list["items"][0]["status"], "ok");
  EXPECT_TRUE(list["items"][0]["score"].is_null());  // no scene: not ranked
  EXPECT_GT(list["items"][0]["violations"].get<int>(), 0);
}

TEST_F(RealTripE2E, DetailSaysWhyThereAreNoForces) {
  const json t = get_json(trip_path());
  // The route: the header's once parsed, the rows' 交路id until then (in the reason).
  if (!t["trip"]["route"].is_null()) {
    EXPECT_EQ(t["trip"]["route"], "5");
  }
  const json& a = t["analysis"];
  EXPECT_EQ(a["status"], "ok");
  EXPECT_TRUE(a["line"].is_null());
  EXPECT_EQ(a["forces"]["available"], false);
  EXPECT_EQ(a["forces"]["reason"], "no line profile for route 5");
  ASSERT_TRUE(a["train"].is_object());
  if (t["trip"]["gross_t"].is_number()) {  // header facts after LKJ开始 parsed
    EXPECT_EQ(t["trip"]["gross_t"], 1529.0);
    EXPECT_EQ(t["trip"]["cars"], 50);
    EXPECT_EQ(a["train"]["class"], "ordinary_freight");
  }
  EXPECT_TRUE(t["scenes"].empty());
  // Key points of the whole trip, each with speed, km post and reduction at B.
  ASSERT_FALSE(t["cycles"].empty());
  for (const auto& c : t["cycles"]) {
    EXPECT_TRUE(c["B"]["speed_kmh"].is_number()) << c.dump();
    EXPECT_TRUE(c["B"]["km_post_m"].is_number()) << c.dump();
    EXPECT_TRUE(c["B"]["reduction_kpa"].is_number()) << c.dump();
    EXPECT_TRUE(c["C"].is_object() && c["D"].is_object()) << c.dump();
  }
  // Standstill tests and charging reported; no violation in the charging (274 s).
  EXPECT_GE(a["standstill_tests"].size(), 4u);
  ASSERT_FALSE(a["charging"].empty());
  EXPECT_EQ(a["charging"][0]["from_kpa"], 0.0);
  bool emergency = false;
  for (const auto& v : t["violations"]) {
    EXPECT_GT(v["t_s"].get<double>(), 274.0) << v.dump();
    if (v["rule_id"] == "emergency_application") {
      emergency = true;
      EXPECT_NEAR(v["value"].get<double>(), 74.0, 1.0);
    }
  }
  EXPECT_TRUE(emergency);
}

TEST_F(RealTripE2E, TimelineSeriesWithoutForces) {
  const json s = get_json(trip_path() + "/series?points=1000");
  ASSERT_GT(s["points"].get<int>(), 500);
  int speed = 0, pipe = 0, force = 0;
  for (std::size_t i = 0; i < s["t_s"].size(); ++i) {
    speed += s["speed_kmh"][i].is_number();
    pipe += s["pipe_kpa"][i].is_number();
    force += s["max_tensile_kn"][i].is_number() + s["speed_reconstructed_kmh"][i].is_number();
  }
  EXPECT_GT(speed, 500);
  EXPECT_GT(pipe, 500);
  EXPECT_EQ(force, 0);  // nothing reconstructed
  EXPECT_FALSE(s["markers"].empty());  // B / C / D of the whole-trip cycles
  const json f = get_json(trip_path() + "/forces");
  EXPECT_TRUE(f["scenes"].empty());
}

}  // namespace
