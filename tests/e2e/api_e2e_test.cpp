// ingest -> score -> API over real HTTP on loopback. The store is the shared
// ctest fixture `e2e_store` (tests/e2e/make_store.sh: 6 generated trips of 3
// drivers, ingested and scored by the binary's own commands, plus 2 spare LKJ
// files not ingested). Each test process serves its own snapshot of it
// (VACUUM INTO a temp dir), so tests that write never disturb the others.
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <unistd.h>

#include "service/store/recommendations.h"
#include "service/store/scoring_batch.h"
#include "service/store/store.h"
#include "tests/e2e/loopback_server.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kAnalyst = "analyst-token-0123456789";
constexpr const char* kDriverA = "driver-a-token-abcdef0123";

fs::path e2e_dir() {
  if (const char* d = std::getenv("LTD_E2E_DIR")) return d;
  return LTD_E2E_DIR_DEFAULT;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<fs::path> lkj_files(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().string().find(".truth.json") == std::string::npos) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Logical fingerprint of the event tables plus the bytes of the store file
// and its WAL: a rejected or duplicate upload must leave all of it as it was.
std::string store_fingerprint(const fs::path& db) {
  std::string out;
  {
    ltd::store::Connection c(db.string(), /*read_only=*/true);
    auto st = c.prepare(
        "SELECT (SELECT COUNT(*) FROM files), (SELECT COUNT(*) FROM trips), "
        "(SELECT COUNT(*) FROM records), (SELECT IFNULL(group_concat(sha256), '') FROM "
        "(SELECT sha256 FROM files ORDER BY id))");
    st.step();
    out = std::to_string(st.int64(0)) + "/" + std::to_string(st.int64(1)) + "/" +
          std::to_string(st.int64(2)) + "/" + st.text(3);
  }
  out += "\nmain:" + std::to_string(std::hash<std::string>{}(read_file(db)));
  const fs::path wal = db.string() + "-wal";
  out += "\nwal:" + (fs::exists(wal) ? std::to_string(std::hash<std::string>{}(read_file(wal)))
                                     : std::string("none"));
  return out;
}

class ApiE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path shared = e2e_dir() / "store.db";
    if (!fs::exists(shared)) {
      setup_error_ = shared.string() +
                     " missing: run the ctest fixture (ctest -R 'e2e|ApiE2E') or "
                     "tests/e2e/make_store.sh LTDSCORE_BIN SOURCE_DIR " + e2e_dir().string();
      return;
    }
    dir_ = fs::temp_directory_path() / ("ltd_api_e2e_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_ = dir_ / "store.db";
    {
      // A consistent one-file snapshot, whatever else reads the shared store.
      ltd::store::Connection src(shared.string(), /*read_only=*/true);
      src.exec("VACUUM INTO '" + db_.string() + "'");
    }
    { ltd::store::Store s(db_.string(), ltd::store::Store::Mode::kMustExist); }  // WAL, checks
    {
      ltd::store::Store s(db_.string(), ltd::store::Store::Mode::kMustExist);
      auto st = s.db().prepare("SELECT MIN(driver_id), MAX(driver_id) FROM trips");
      st.step();
      driver_a_ = st.text(0);
      driver_b_ = st.text(1);
    }
    server_ = new ltd::e2e::LoopbackServer(
        db_.string(),
        json{{"max_body_bytes", 4 << 20},
             {"max_page_size", 100},
             {"max_points", 2000},
             {"tokens",
              {{{"name", "analyst"}, {"role", "analyst"}, {"token", kAnalyst}},
               {{"name", "a"}, {"role", "driver"}, {"driver_id", driver_a_}, {"token", kDriverA}}}}});
    port_ = server_->port();
  }
  void SetUp() override {
    if (!setup_error_.empty()) GTEST_FAIL() << setup_error_;
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  static httplib::Result get(const std::string& path, const char* token = kAnalyst) {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(30, 0);
    httplib::Headers h;
    if (token) h.emplace("Authorization", std::string("Bearer ") + token);
    return c.Get(path.c_str(), h);
  }
  static json get_json(const std::string& path, int status = 200, const char* token = kAnalyst) {
    auto r = get(path, token);
    EXPECT_TRUE(r) << path;
    if (!r) return {};
    EXPECT_EQ(r->status, status) << path << ": " << r->body.substr(0, 300);
    return json::parse(r->body, nullptr, false);
  }
  // An error answer: status, code, and a message that contains `names` (the
  // parameter) and no internals.
  static void expect_error(const std::string& path, int status, const std::string& code,
                           const std::string& names = "", const char* token = kAnalyst) {
    auto j = get_json(path, status, token);
    ASSERT_TRUE(j.is_object()) << path;
    EXPECT_EQ(j["code"], code) << path;
    ASSERT_TRUE(j["message"].is_string()) << path;
    const std::string m = j["message"];
    if (!names.empty()) {
      EXPECT_NE(m.find(names), std::string::npos) << path << ": " << m;
    }
    for (const char* internal : {"sqlite", "SQL", "SELECT", ".cpp", "what()"})
      EXPECT_EQ(m.find(internal), std::string::npos) << path << ": " << m;
    EXPECT_EQ(j.size(), 2u) << path << ": " << j.dump();
  }
  static std::int64_t first_trip() {
    auto j = get_json("/api/v1/trips?limit=1");
    return j["items"][0]["trip_id"].get<std::int64_t>();
  }

  static inline std::string setup_error_;
  static inline fs::path dir_, db_;
  static inline std::string driver_a_, driver_b_;
  static inline ltd::e2e::LoopbackServer* server_ = nullptr;
  static inline int port_ = 0;
};

TEST_F(ApiE2E, DriversAreRankedWithScores) {
  auto j = get_json("/api/v1/drivers?profile=safety_first");
  ASSERT_TRUE(j["drivers"].is_array());
  ASSERT_EQ(j["drivers"].size(), 3u);
  double prev = 2.0;
  int rank = 0;
  for (const auto& d : j["drivers"]) {
    EXPECT_EQ(d["trips"], 2);
    EXPECT_EQ(d["scored_trips"], 2);
    ASSERT_TRUE(d["mean_score"].is_number()) << d.dump();
    EXPECT_LE(d["mean_score"].get<double>(), prev);
    prev = d["mean_score"].get<double>();
    EXPECT_EQ(d["rank"], ++rank);
    EXPECT_LE(d["worst_score"].get<double>(), d["mean_score"].get<double>());
    EXPECT_GE(d["best_score"].get<double>(), d["mean_score"].get<double>());
  }
  auto e = get_json("/api/v1/drivers?profile=energy_first");
  EXPECT_EQ(e["profile"], "energy_first");
  EXPECT_EQ(e["drivers"].size(), 3u);
}

// Issue #5 must-hold "drivers ranked as their habits imply", on the fixture's
// generated drivers (their archetypes are in the truth files): under the
// safety-first profile the steady driver (release ~42 km/h, moderate electric
// braking) ranks above the early, low-speed releaser (~34 km/h), and the
// high-release driver who brakes electrically near full level (larger
// compressive forces, eb-at-full-level breaks) ranks last.
TEST_F(ApiE2E, DriversAreRankedAsTheirHabitsImply) {
  std::map<std::string, std::string> archetype;  // driver id -> archetype
  for (const auto& e : fs::directory_iterator(e2e_dir() / "fleet")) {
    if (!e.path().string().ends_with(".truth.json")) continue;
    const auto t = nlohmann::json::parse(read_file(e.path()));
    archetype[t["driver"]["id"].get<std::string>()] = t["driver"]["archetype"].get<std::string>();
  }
  auto j = get_json("/api/v1/drivers?profile=safety_first");
  std::map<std::string, int> rank;  // archetype -> rank
  std::map<std::string, double> score;
  for (const auto& d : j["drivers"]) {
    const std::string a = archetype[d["driver_id"].get<std::string>()];
    rank[a] = d["rank"].get<int>();
    score[a] = d["mean_score"].get<double>();
  }
  ASSERT_TRUE(rank.count("steady") && rank.count("early_low_release") &&
              rank.count("high_release_heavy_eb"))
      << j.dump();
  EXPECT_LT(rank["steady"], rank["early_low_release"]);
  EXPECT_GT(score["steady"], score["early_low_release"]);
  EXPECT_EQ(rank["high_release_heavy_eb"], 3);
}

TEST_F(ApiE2E, FeedbackHasTrendKeyPointsAndAdvice) {
  auto j = get_json("/api/v1/drivers/" + driver_a_ + "/feedback");
  EXPECT_EQ(j["driver"]["driver_id"], driver_a_);
  EXPECT_EQ(j["trips"].size(), 2u);
  for (const auto& t : j["trips"]) EXPECT_TRUE(t["score"].is_number()) << t.dump();
  ASSERT_TRUE(j["trend"].contains("safety_first"));
  EXPECT_EQ(j["trend"]["safety_first"].size(), 2u);
  EXPECT_TRUE(j["trend"].contains("energy_first"));
  ASSERT_FALSE(j["scenes"].empty());
  bool has_vc = false;
  for (const auto& kp : j["scenes"][0]["key_points"]) {
    if (kp["name"] == "v_C") has_vc = kp["driver"].is_number();
    // No optimiser run in the fixture: nothing is recommended.
    EXPECT_TRUE(kp["recommended"].is_null()) << kp.dump();
  }
  EXPECT_TRUE(has_vc) << j["scenes"][0].dump();
  EXPECT_TRUE(j["scenes"][0]["recommendation"].is_null());
  ASSERT_TRUE(j["advice"].is_array());
  for (const auto& a : j["advice"]) EXPECT_TRUE(a.is_string());
  // Every scene where the driver has a release speed gets a sentence with numbers.
  for (const auto& sc : j["scenes"]) {
    bool known = false;
    for (const auto& kp : sc["key_points"])
      if (kp["name"] == "v_C") known = kp["driver"].is_number();
    if (!known) continue;
    bool said = false;
    for (const auto& a : j["advice"]) {
      const std::string s = a;
      said |= s.find(sc["scene_id"].get<std::string>()) != std::string::npos &&
              s.find("km/h") != std::string::npos;
    }
    EXPECT_TRUE(said) << sc["scene_id"] << " in " << j["advice"].dump();
  }
}

// A recommendation run for (scene, train class) without cycles, verified at
// the fine step (as `optimize` stores it unless --no-verify).
ltd::store::RecommendationRun verified_run(const std::string& scene_id,
                                           const std::string& train_class) {
  ltd::store::RecommendationRun run;
  run.scene_id = scene_id;
  run.train_class = train_class;
  run.line_name = "daqin-demo";
  run.formation = "HXD1 + C80×105 + HXD1 + C80×105";
  run.engine_version = "test";
  run.options = {{"test", true}};
  run.seed = 1;
  run.generations = 3;
  run.population = 4;
  run.search_dt_s = 0.05;
  run.verify_dt_s = 0.005;
  run.entry_speed_kmh = 70;
  return run;
}

// The optimiser's recommendation for (scene, train class), written through the
// store API, shows up in the feedback's key points and advice; and a cached
// feedback is not served stale after it was written.
TEST_F(ApiE2E, FeedbackShowsTheRecommendedManipulation) {
  const std::string path = "/api/v1/drivers/" + driver_a_ + "/feedback";
  auto before = get_json(path);
  ASSERT_FALSE(before["scenes"].empty());
  const json scene = before["scenes"][0];
  const std::string scene_id = scene["scene_id"];
  std::map<std::string, json> mine;
  for (const auto& kp : scene["key_points"]) mine[kp["name"]] = kp["driver"];
  ASSERT_TRUE(mine["v_C"].is_number());
  std::string train_class;
  {
    ltd::store::Connection c(db_.string(), true);
    auto st = c.prepare(
        "SELECT train_class FROM current_scene_results WHERE scene_id = ?1 AND driver_id = ?2 "
        "LIMIT 1");
    st.bind(1, scene_id).bind(2, driver_a_);
    ASSERT_TRUE(st.step());
    train_class = st.text(0);
  }
  // Release 9 km/h above the driver's median, EB 0.4 during the application.
  const double v_c = std::round(mine["v_C"].get<double>()) + 9.0;
  ltd::store::RecommendationRun run = verified_run(scene_id, train_class);
  for (int i = 0; i < 2; ++i) {
    ltd::store::RecommendationCycle c;
    c.cycle = i;
    c.chromosome = 1234 + i;
    c.v_b_kmh = 66 + 2 * i;  // median 67
    c.v_c_kmh = v_c;
    c.n_bc = 0.4;
    c.n_cc = 0.5 + 0.1 * i;  // median 0.55
    c.reduction_kpa = 50;
    c.max_tensile_kn = 420;
    c.max_compressive_kn = 410;
    c.t_run_s = 300;
    c.t_goal_s = 300;
    run.cycles.push_back(c);
  }
  {
    ltd::store::Store s(db_.string(), ltd::store::Store::Mode::kMustExist);
    ltd::store::write_recommendation(s.db(), run);
  }
  auto j = get_json(path);
  json got;
  for (const auto& s : j["scenes"])
    if (s["scene_id"] == scene_id) got = s;
  ASSERT_TRUE(got.is_object());
  std::map<std::string, json> rec;
  for (const auto& kp : got["key_points"]) rec[kp["name"]] = kp["recommended"];
  EXPECT_EQ(rec["v_B"], 67.0);
  EXPECT_EQ(rec["v_C"], v_c);
  EXPECT_EQ(rec["reduction"], 50.0);
  EXPECT_EQ(rec["N_BC1"], 0.4);
  EXPECT_EQ(rec["N_C1C2"], 0.55);
  EXPECT_TRUE(rec["N_C2D"].is_null());
  EXPECT_TRUE(rec["release_to_next"].is_null());
  ASSERT_TRUE(got["recommendation"].is_object()) << got.dump();
  EXPECT_EQ(got["recommendation"]["run_id"], run.id);
  EXPECT_EQ(got["recommendation"]["train_class"], train_class);
  EXPECT_EQ(got["recommendation"]["cycles"].size(), 2u);
  EXPECT_EQ(got["recommendation"]["cycles"][1]["v_b_kmh"], 68.0);
  // The advice quotes both numbers.
  char want[128];
  std::snprintf(want, sizeof want, "release at %.0f km/h instead of %.0f km/h", v_c,
                mine["v_C"].get<double>());
  bool found = false;
  for (const auto& a : j["advice"]) {
    const std::string s = a;
    if (s.find(want) != std::string::npos && s.find(scene_id) != std::string::npos) {
      found = true;
      EXPECT_NE(s.find("hold electric braking near 40 % during the application"), std::string::npos)
          << s;
    }
  }
  EXPECT_TRUE(found) << want << " in " << j["advice"].dump();
  // Another driver of another scene without a recommendation is unaffected.
  auto b = get_json("/api/v1/drivers/" + driver_b_ + "/feedback");
  for (const auto& s : b["scenes"])
    if (s["scene_id"] != scene_id) {
      EXPECT_TRUE(s["recommendation"].is_null());
    }
}

// An infeasible recommendation, or one never re-run at the verification step
// (optimize --no-verify), never reaches a driver: when it is the current one,
// the feedback recommends nothing for that scene and gives no advice from it.
TEST_F(ApiE2E, FeedbackHidesInfeasibleOrUnverifiedRecommendations) {
  const std::string path = "/api/v1/drivers/" + driver_a_ + "/feedback";
  auto before = get_json(path);
  ASSERT_FALSE(before["scenes"].empty());
  const std::string scene_id = before["scenes"][0]["scene_id"];
  const std::string train_class = before["scenes"][0]["train_class"];
  ltd::store::RecommendationRun run = verified_run(scene_id, train_class);
  ltd::store::RecommendationCycle c;
  c.v_b_kmh = 66;
  c.v_c_kmh = 40;
  c.n_bc = 0.4;
  c.n_cc = 0.5;
  c.reduction_kpa = 170;
  c.max_tensile_kn = 2400;  // over the limit
  c.max_compressive_kn = 410;
  c.t_run_s = 300;
  c.t_goal_s = 300;
  c.feasible = false;
  run.cycles.push_back(c);
  run.feasible = false;
  auto store_run = [&] {
    ltd::store::Store s(db_.string(), ltd::store::Store::Mode::kMustExist);
    ltd::store::write_recommendation(s.db(), run);
  };
  const auto advises = [](const json& feedback) {  // the advice drawn from this run
    for (const auto& a : feedback["advice"])
      if (a.get<std::string>().find("reduce the pipe by 170 kPa") != std::string::npos) return true;
    return false;
  };
  auto expect_none = [&](const std::string& what) {
    auto j = get_json(path);
    bool seen = false;
    for (const auto& s : j["scenes"]) {
      if (s["scene_id"] != scene_id) continue;
      seen = true;
      EXPECT_TRUE(s["recommendation"].is_null()) << what << ": " << s.dump();
      for (const auto& kp : s["key_points"])
        EXPECT_TRUE(kp["recommended"].is_null()) << what << ": " << kp.dump();
    }
    EXPECT_TRUE(seen) << what;
    EXPECT_FALSE(advises(j)) << what << ": " << j["advice"].dump();
  };
  store_run();
  expect_none("infeasible");
  // Feasible by the search step only, never verified.
  run.feasible = true;
  run.cycles[0].feasible = true;
  run.cycles[0].max_tensile_kn = 420;
  run.verify_dt_s.reset();
  store_run();
  expect_none("unverified");
  // The same run verified does reach the driver.
  run.verify_dt_s = 0.005;
  store_run();
  auto j = get_json(path);
  bool shown = false;
  for (const auto& s : j["scenes"])
    if (s["scene_id"] == scene_id) shown = s["recommendation"].is_object();
  EXPECT_TRUE(shown) << j.dump();
  EXPECT_TRUE(advises(j)) << j["advice"].dump();
}

TEST_F(ApiE2E, DriverTokenIsolation) {
  auto own = get_json("/api/v1/drivers/" + driver_a_ + "/feedback", 200, kDriverA);
  EXPECT_EQ(own["driver"]["driver_id"], driver_a_);
  expect_error("/api/v1/drivers/" + driver_b_ + "/feedback", 403, "Forbidden", "", kDriverA);
  auto list = get_json("/api/v1/trips", 200, kDriverA);
  EXPECT_EQ(list["total"], 2);
  for (const auto& t : list["items"]) EXPECT_EQ(t["driver_id"], driver_a_);
  auto drivers = get_json("/api/v1/drivers", 200, kDriverA);
  ASSERT_EQ(drivers["drivers"].size(), 1u);
  EXPECT_EQ(drivers["drivers"][0]["driver_id"], driver_a_);
  expect_error("/api/v1/trips?driver=" + driver_b_, 403, "Forbidden", "", kDriverA);
  // A trip of driver B, by id, is forbidden too (and the body tells nothing of it).
  auto b = get_json("/api/v1/trips?driver=" + driver_b_);
  ASSERT_FALSE(b["items"].empty());
  const std::string tb = std::to_string(b["items"][0]["trip_id"].get<std::int64_t>());
  for (const std::string& p : {"/api/v1/trips/" + tb, "/api/v1/trips/" + tb + "/series",
                               "/api/v1/trips/" + tb + "/forces"}) {
    auto r = get(p, kDriverA);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 403) << p;
    EXPECT_EQ(r->body.find(driver_b_), std::string::npos) << p;
  }
  // His own trips he reads.
  const std::string ta = std::to_string(list["items"][0]["trip_id"].get<std::int64_t>());
  get_json("/api/v1/trips/" + ta, 200, kDriverA);
  get_json("/api/v1/trips/" + ta + "/series?points=100", 200, kDriverA);
  // Fleet-wide reads are for analysts.
  expect_error("/api/v1/scenes", 403, "Forbidden", "", kDriverA);
  expect_error("/api/v1/scores.csv", 403, "Forbidden", "", kDriverA);
}

TEST_F(ApiE2E, AuthErrorsAre401) {
  // No token, wrong token: 401 and a JSON error; the bad token is not echoed.
  expect_error("/api/v1/drivers", 401, "Unauthorized", "", nullptr);
  expect_error("/api/v1/drivers/" + driver_a_ + "/feedback", 401, "Unauthorized", "", nullptr);
  expect_error("/api/v1/trips", 401, "Unauthorized", "", nullptr);
  auto r = get("/api/v1/drivers", "wrong-token-wrong-token-00");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 401);
  EXPECT_EQ(json::parse(r->body)["code"], "Unauthorized");
  EXPECT_EQ(r->get_header_value("WWW-Authenticate"), "Bearer");
  EXPECT_EQ(r->body.find("wrong-token"), std::string::npos);
  // Public: health, version, OpenAPI, static files.
  get_json("/api/v1/health", 200, nullptr);
  get_json("/api/v1/version", 200, nullptr);
  auto idx = get("/", nullptr);
  ASSERT_TRUE(idx);
  EXPECT_EQ(idx->status, 200);
}

TEST_F(ApiE2E, BadParametersAre400NamingTheParameter) {
  const std::string t = std::to_string(first_trip());
  const std::pair<std::string, std::string> cases[] = {
      {"/api/v1/drivers?profile=nope", "profile"},
      {"/api/v1/drivers/" + driver_a_ + "/feedback?profile=nope", "profile"},
      {"/api/v1/trips?limit=0", "limit"},
      {"/api/v1/trips?limit=101", "limit"},  // over max_page_size
      {"/api/v1/trips?limit=ten", "limit"},
      {"/api/v1/trips?offset=-1", "offset"},
      {"/api/v1/trips?from=2026-13-01", "from"},
      {"/api/v1/trips?from=2024-02-31", "from"},  // no such day
      {"/api/v1/trips?to=2023-02-29", "to"},      // not a leap year
      {"/api/v1/trips?from=2024-1-01", "from"},
      {"/api/v1/trips?from=2024-01-01x", "from"},
      {"/api/v1/trips?min_score=0x10", "min_score"},  // hex
      {"/api/v1/trips?min_score=nan", "min_score"},
      {"/api/v1/trips?max_score=0.5abc", "max_score"},
      {"/api/v1/trips?to=yesterday", "to"},
      {"/api/v1/trips?min_score=high", "min_score"},
      {"/api/v1/trips?max_score=1e999", "max_score"},
      {"/api/v1/trips?profile=nope", "profile"},
      {"/api/v1/trips/abc", "id"},
      {"/api/v1/trips/0", "id"},
      {"/api/v1/trips/" + t + "/series?points=1", "points"},
      {"/api/v1/trips/" + t + "/series?points=999999", "points"},  // over max_points
      {"/api/v1/trips/" + t + "/series?points=x", "points"},
      {"/api/v1/trips/abc/forces", "id"},
      {"/api/v1/scenes?profile=nope", "profile"},
      {"/api/v1/scores.csv?profile=nope", "profile"},
  };
  for (const auto& [path, name] : cases) {
    SCOPED_TRACE(path);
    expect_error(path, 400, "InvalidParameter", name);
  }
  auto s = get_json("/api/v1/scenes");
  ASSERT_FALSE(s["scenes"].empty());
  const std::string scene = s["scenes"][0]["scene_id"];
  expect_error("/api/v1/scenes/" + scene + "/leaderboard?limit=0", 400, "InvalidParameter", "limit");
  // Upload parameters.
  httplib::Client c("127.0.0.1", port_);
  httplib::Headers h{{"Authorization", std::string("Bearer ") + kAnalyst}};
  auto empty = c.Post("/api/v1/uploads?name=x.csv", h, "", "application/octet-stream");
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->status, 400);
  EXPECT_NE(json::parse(empty->body)["message"].get<std::string>().find("body"), std::string::npos);
  auto longname = c.Post(("/api/v1/uploads?name=" + std::string(300, 'n')).c_str(), h, "x",
                         "application/octet-stream");
  ASSERT_TRUE(longname);
  EXPECT_EQ(longname->status, 400);
  EXPECT_NE(json::parse(longname->body)["message"].get<std::string>().find("name"),
            std::string::npos);
}

TEST_F(ApiE2E, NotFoundAndMethodErrors) {
  expect_error("/api/v1/trips/999999", 404, "NotFound");
  expect_error("/api/v1/trips/999999/series", 404, "NotFound");
  expect_error("/api/v1/trips/999999/forces", 404, "NotFound");
  expect_error("/api/v1/drivers/no-such-driver/feedback", 404, "NotFound");
  expect_error("/api/v1/scenes/nope/leaderboard", 404, "NotFound");
  expect_error("/api/v1/nope", 404, "NotFound");
  expect_error("/no-such-file.js", 404, "NotFound", "", nullptr);
  for (const char* evil : {"/../CMakeLists.txt", "/%2e%2e/CMakeLists.txt", "/..%2fREADME.md"}) {
    auto r = get(evil, nullptr);
    ASSERT_TRUE(r) << evil;
    EXPECT_NE(r->status, 200) << evil;
    EXPECT_EQ(r->body.find("cmake_minimum_required"), std::string::npos) << evil;
  }
  httplib::Client c("127.0.0.1", port_);
  httplib::Headers h{{"Authorization", std::string("Bearer ") + kAnalyst}};
  auto r = c.Post("/api/v1/trips", h, "{}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 405);
  EXPECT_EQ(json::parse(r->body)["code"], "MethodNotAllowed");
}

TEST_F(ApiE2E, TripsFilterAndPaginate) {
  auto all = get_json("/api/v1/trips?limit=100");
  EXPECT_EQ(all["total"], 6);
  ASSERT_EQ(all["items"].size(), 6u);
  std::set<std::int64_t> ids;
  for (const auto& t : all["items"]) {
    ids.insert(t["trip_id"].get<std::int64_t>());
    EXPECT_EQ(t["status"], "ok");
    EXPECT_TRUE(t["score"].is_number());
  }
  auto p1 = get_json("/api/v1/trips?limit=4&offset=0");
  auto p2 = get_json("/api/v1/trips?limit=4&offset=4");
  EXPECT_EQ(p1["items"].size(), 4u);
  EXPECT_EQ(p2["items"].size(), 2u);
  std::set<std::int64_t> paged;
  for (const auto* p : {&p1, &p2})
    for (const auto& t : (*p)["items"]) paged.insert(t["trip_id"].get<std::int64_t>());
  EXPECT_EQ(paged, ids);
  auto by_driver = get_json("/api/v1/trips?driver=" + driver_a_);
  EXPECT_EQ(by_driver["total"], 2);
  const std::string train = all["items"][0]["train_number"];
  auto by_train = get_json("/api/v1/trips?train=" + train);
  EXPECT_GE(by_train["total"].get<int>(), 1);
  for (const auto& t : by_train["items"]) EXPECT_EQ(t["train_number"], train);
  // Score range: a threshold between the scores splits the trips.
  std::vector<double> scores;
  for (const auto& t : all["items"]) scores.push_back(t["score"]);
  std::sort(scores.begin(), scores.end());
  const double mid = 0.5 * (scores[2] + scores[3]);
  auto hi = get_json("/api/v1/trips?min_score=" + std::to_string(mid));
  auto lo = get_json("/api/v1/trips?max_score=" + std::to_string(mid));
  EXPECT_EQ(hi["total"].get<int>() + lo["total"].get<int>(), 6);
  EXPECT_EQ(get_json("/api/v1/trips?min_score=2")["total"], 0);
  // Dates: every trip starts on or after 1990, none after 2999.
  EXPECT_EQ(get_json("/api/v1/trips?from=1990-01-01")["total"], 6);
  EXPECT_EQ(get_json("/api/v1/trips?to=1990-01-01")["total"], 0);
  auto s = get_json("/api/v1/scenes");
  ASSERT_FALSE(s["scenes"].empty());
  auto by_scene = get_json("/api/v1/trips?scene=" + s["scenes"][0]["scene_id"].get<std::string>());
  EXPECT_EQ(by_scene["total"], s["scenes"][0]["trips"]);
}

TEST_F(ApiE2E, TripDetailSeriesAndForces) {
  const auto id = first_trip();
  auto t = get_json("/api/v1/trips/" + std::to_string(id));
  EXPECT_EQ(t["trip"]["trip_id"], id);
  EXPECT_EQ(t["analysis"]["status"], "ok");
  ASSERT_FALSE(t["scenes"].empty());
  const auto& scene = t["scenes"][0];
  EXPECT_FALSE(scene["cycles"].empty());
  EXPECT_TRUE(scene["reconstruction"]["speed_error_mean_kmh"].is_number());
  EXPECT_TRUE(scene["scores"].contains("safety_first"));

  auto s = get_json("/api/v1/trips/" + std::to_string(id) + "/series?points=300");
  ASSERT_TRUE(s["t_s"].is_array());
  EXPECT_LE(s["t_s"].size(), 300u);
  EXPECT_GT(s["t_s"].size(), 50u);
  EXPECT_EQ(s["points"], s["t_s"].size());
  for (const char* k : {"km_post_m", "speed_kmh", "speed_reconstructed_kmh", "limit_kmh",
                        "pipe_kpa", "cylinder_kpa", "eq_res_kpa", "handle_level", "eb_level",
                        "max_tensile_kn", "max_compressive_kn"})
    EXPECT_EQ(s[k].size(), s["t_s"].size()) << k;
  int recorded = 0;
  for (const auto& v : s["speed_kmh"]) recorded += v.is_number();
  EXPECT_GT(recorded, 50);
  for (std::size_t i = 1; i < s["t_s"].size(); ++i)
    EXPECT_LE(s["t_s"][i - 1].get<double>(), s["t_s"][i].get<double>());
  EXPECT_FALSE(s["markers"].empty());
  // The batch stores the reconstructed scene series: over the scenes the
  // reconstructed speed follows the recorded one, the envelope has its signs.
  int reconstructed = 0;
  std::vector<double> diff;
  for (std::size_t i = 0; i < s["t_s"].size(); ++i) {
    const auto& rv = s["speed_reconstructed_kmh"][i];
    if (!rv.is_number()) continue;
    ++reconstructed;
    if (s["speed_kmh"][i].is_number())
      diff.push_back(std::abs(rv.get<double>() - s["speed_kmh"][i].get<double>()));
    if (s["max_tensile_kn"][i].is_number()) {
      EXPECT_GE(s["max_tensile_kn"][i].get<double>(), 0.0);
    }
    if (s["max_compressive_kn"][i].is_number()) {
      EXPECT_LE(s["max_compressive_kn"][i].get<double>(), 0.0);
    }
  }
  EXPECT_GT(reconstructed, 20);
  ASSERT_FALSE(diff.empty());
  std::sort(diff.begin(), diff.end());
  EXPECT_LT(diff[diff.size() / 2], 5.0) << "median |reconstructed - recorded| km/h";

  auto f = get_json("/api/v1/trips/" + std::to_string(id) + "/forces");
  EXPECT_EQ(f["trip_id"], id);
  ASSERT_TRUE(f["scenes"].is_array());
  ASSERT_FALSE(f["scenes"].empty());
  EXPECT_GT(f["scenes"][0]["coupler_force_kn"].size(), 100u) << f["scenes"][0].dump().substr(0, 200);
}

TEST_F(ApiE2E, SceneLeaderboardAndCsv) {
  auto s = get_json("/api/v1/scenes");
  ASSERT_FALSE(s["scenes"].empty());
  const std::string id = s["scenes"][0]["scene_id"];
  auto lb = get_json("/api/v1/scenes/" + id + "/leaderboard");
  ASSERT_FALSE(lb["items"].empty());
  EXPECT_EQ(lb["items"][0]["rank"], 1);
  for (std::size_t i = 1; i < lb["items"].size(); ++i)
    EXPECT_GE(lb["items"][i - 1]["total"].get<double>(), lb["items"][i]["total"].get<double>());
  auto csv = get("/api/v1/scores.csv?profile=energy_first");
  ASSERT_TRUE(csv);
  EXPECT_EQ(csv->status, 200);
  EXPECT_EQ(csv->body.substr(0, 3), "\xEF\xBB\xBF");
  EXPECT_NE(csv->get_header_value("Content-Type").find("text/csv"), std::string::npos);
  EXPECT_NE(csv->body.find("energy_first"), std::string::npos);
  EXPECT_EQ(csv->body.find("safety_first"), std::string::npos);
}

TEST_F(ApiE2E, UploadMalformedLeavesStoreUnchangedAndDuplicateIsReported) {
  httplib::Client c("127.0.0.1", port_);
  c.set_read_timeout(60, 0);
  httplib::Headers h{{"Authorization", std::string("Bearer ") + kAnalyst}};
  const std::string before = store_fingerprint(db_);
  auto bad = c.Post("/api/v1/uploads?name=bad.csv", h,
                    "时间,事件,速度,管压\n10:00:00,开车,10,abc\n", "application/octet-stream");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 422);
  auto err = json::parse(bad->body);
  EXPECT_EQ(err["code"], "Rejected");
  EXPECT_NE(err["message"].get<std::string>().find("bad.csv:2:"), std::string::npos) << bad->body;
  EXPECT_EQ(store_fingerprint(db_), before);

  // A real export with one corrupted value: rejected, named by line, nothing written.
  const auto fleet = lkj_files(e2e_dir() / "fleet");
  ASSERT_FALSE(fleet.empty());
  std::string good = read_file(fleet.front());
  {
    // Corrupt the 管压 (pipe pressure, 14th column) of the last record row.
    std::string broken = good;
    const auto end = broken.find_last_not_of("\r\n");
    const auto line_start = broken.rfind('\n', end) + 1;
    const std::size_t line_no = std::count(broken.begin(), broken.begin() + line_start, '\n') + 1;
    std::size_t field = line_start;
    for (int k = 0; k < 13; ++k) field = broken.find(',', field) + 1;
    const auto field_end = broken.find(',', field);
    ASSERT_NE(field_end, std::string::npos);
    broken.replace(field, field_end - field, "x?");
    auto r = c.Post("/api/v1/uploads?name=broken.0301", h, broken, "application/octet-stream");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 422) << r->body;
    EXPECT_NE(r->body.find("broken.0301:" + std::to_string(line_no) + ":"), std::string::npos)
        << r->body;
    EXPECT_EQ(store_fingerprint(db_), before);
  }

  // Re-uploading a file of the fleet, under another name: duplicate, nothing written.
  auto dup = c.Post("/api/v1/uploads?name=renamed.0301", h, good, "application/octet-stream");
  ASSERT_TRUE(dup);
  EXPECT_EQ(dup->status, 200) << dup->body;
  auto dj = json::parse(dup->body);
  EXPECT_EQ(dj["status"], "duplicate");
  EXPECT_TRUE(dj["trip_id"].is_number());
  EXPECT_EQ(store_fingerprint(db_), before);

  // Writes need an analyst token; over the body limit is 413.
  httplib::Headers d{{"Authorization", std::string("Bearer ") + kDriverA}};
  auto forbidden = c.Post("/api/v1/uploads?name=x.csv", d, good, "application/octet-stream");
  ASSERT_TRUE(forbidden);
  EXPECT_EQ(forbidden->status, 403);
  auto anon = c.Post("/api/v1/uploads?name=x.csv", good, "application/octet-stream");
  ASSERT_TRUE(anon);
  EXPECT_EQ(anon->status, 401);
  auto rescore = c.Post("/api/v1/rescore", d, "", "application/json");
  ASSERT_TRUE(rescore);
  EXPECT_EQ(rescore->status, 403);
  auto over = c.Post("/api/v1/uploads?name=x.csv", h, std::string(5 << 20, 'x'),
                     "application/octet-stream");
  ASSERT_TRUE(over);
  EXPECT_EQ(over->status, 413);
  EXPECT_EQ(json::parse(over->body)["code"], "PayloadTooLarge");
  EXPECT_EQ(store_fingerprint(db_), before);

  // A new file is ingested and listed at once (unscored until the next batch).
  const auto spare = lkj_files(e2e_dir() / "spare");
  ASSERT_FALSE(spare.empty());
  auto ok = c.Post(("/api/v1/uploads?name=" + spare.front().filename().string()).c_str(), h,
                   read_file(spare.front()), "application/octet-stream");
  ASSERT_TRUE(ok);
  ASSERT_EQ(ok->status, 201) << ok->body;
  auto oj = json::parse(ok->body);
  EXPECT_EQ(oj["status"], "ingested");
  EXPECT_GT(oj["rows"].get<int>(), 100);
  auto t = get_json("/api/v1/trips/" + std::to_string(oj["trip_id"].get<std::int64_t>()));
  EXPECT_EQ(t["analysis"]["status"], "unscored") << t["analysis"].dump();
  EXPECT_EQ(get_json("/api/v1/trips")["total"], 7);
}

// Serving while a scoring batch (a full rebuild under other options, so the
// views must switch run as a whole) and an ingest (another process) write the
// same store: every answer is 200, the old results stay visible until the new
// run completes, the switch is atomic (no request started after one saw the new
// run sees the old one), and nothing cached is served stale afterwards.
TEST_F(ApiE2E, ServingWhileABatchScoresAndAnIngestRuns) {
  auto trips0 = get_json("/api/v1/trips?limit=100");
  ASSERT_EQ(trips0["total"], 6);
  std::vector<std::int64_t> ids;
  for (const auto& t : trips0["items"]) ids.push_back(t["trip_id"]);
  auto detail0 = get_json("/api/v1/trips/" + std::to_string(ids[0]));
  const std::int64_t old_run = detail0["analysis"]["run_id"];
  auto fb0 = get_json("/api/v1/drivers/" + driver_a_ + "/feedback");
  ASSERT_FALSE(fb0["scenes"].empty());
  // The fixture reconstructs: the force indicator is known before the rebuild.
  ASSERT_TRUE(fb0["scenes"][0]["indicators"]["f_cmax_kn"]["driver"].is_number()) << fb0.dump();

  std::atomic<bool> writers_done{false};
  std::atomic<int> clock{0};
  struct Seen {
    int start, end;
    std::int64_t run;
  };
  std::mutex mu;
  std::vector<Seen> seen;
  std::vector<std::string> errors;
  std::atomic<int> requests{0};
  auto fail = [&](const std::string& e) {
    std::lock_guard<std::mutex> l(mu);
    if (errors.size() < 20) errors.push_back(e);
  };
  auto reader = [&](int which) {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(30, 0);
    httplib::Headers h{{"Authorization", std::string("Bearer ") + kAnalyst}};
    for (std::size_t i = which; !writers_done.load(); ++i) {
      const std::int64_t id = ids[i % ids.size()];
      const std::string paths[] = {"/api/v1/trips/" + std::to_string(id),
                                   "/api/v1/trips?limit=100",
                                   "/api/v1/drivers",
                                   "/api/v1/drivers/" + driver_a_ + "/feedback",
                                   "/api/v1/trips/" + std::to_string(id) + "/series?points=200",
                                   "/api/v1/scenes"};
      const std::string& p = paths[i % 6];
      const int start = ++clock;
      auto r = c.Get(p.c_str(), h);
      const int end = ++clock;
      ++requests;
      if (!r || r->status != 200) {
        fail(p + ": " + (r ? std::to_string(r->status) + " " + r->body.substr(0, 200) : "no answer"));
        continue;
      }
      json j = json::parse(r->body, nullptr, false);
      if (j.is_discarded()) {
        fail(p + ": not JSON");
        continue;
      }
      if (i % 6 == 0) {
        if (!j["analysis"].is_object() || j["analysis"]["status"] != "ok") {
          fail(p + ": no current analysis: " + j["analysis"].dump());
          continue;
        }
        std::lock_guard<std::mutex> l(mu);
        seen.push_back({start, end, j["analysis"]["run_id"].get<std::int64_t>()});
      } else if (i % 6 == 1) {
        if (j["items"].size() != j["total"].get<std::size_t>()) fail(p + ": total != items");
        for (const auto& t : j["items"]) {
          const bool old_trip = std::find(ids.begin(), ids.end(), t["trip_id"]) != ids.end();
          if (old_trip && (t["status"] != "ok" || !t["score"].is_number()))
            fail(p + ": scored trip shown without its result: " + t.dump());
        }
      } else if (i % 6 == 2) {
        if (j["drivers"].size() != 3u) fail(p + ": " + std::to_string(j["drivers"].size()) + " drivers");
        for (const auto& d : j["drivers"])
          if (!d["mean_score"].is_number()) fail(p + ": driver without score: " + d.dump());
      } else if (i % 6 == 3) {
        if (j["scenes"].empty() || j["trips"].size() < 2) fail(p + ": " + r->body.substr(0, 200));
      } else if (i % 6 == 4) {
        if (j["t_s"].empty() || j["t_s"].size() != j["speed_kmh"].size()) fail(p + ": bad series");
      }
    }
  };

  ltd::store::BatchSummary summary;
  std::string batch_error;
  std::thread batch([&] {
    try {
      ltd::store::Store s(db_.string(), ltd::store::Store::Mode::kMustExist);
      ltd::store::BatchOptions o;
      o.rebuild = true;
      o.jobs = 1;
      o.engine_version = "e2e-rebuild";
      o.analysis.reconstruct = false;  // fast; and a new parameter hash
      o.trip_delay_ms = 250;           // keeps the run open while we read
      summary = ltd::store::run_batch(s, o);
    } catch (const std::exception& e) {
      batch_error = e.what();
    }
  });
  // The ingest: the binary in another process, one spare file after the other.
  int ingest_rc = 0;
  std::thread ingest([&] {
    for (const auto& f : lkj_files(e2e_dir() / "spare")) {
      std::this_thread::sleep_for(std::chrono::milliseconds(400));
      const std::string cmd = std::string(LTDSCORE_BIN) + " ingest '" + f.string() + "' --db '" +
                              db_.string() + "' >/dev/null 2>&1";
      const int rc = std::system(cmd.c_str());
      ingest_rc |= WEXITSTATUS(rc);
    }
  });
  std::thread r1(reader, 0), r2(reader, 1);
  batch.join();
  ingest.join();
  writers_done = true;
  r1.join();
  r2.join();

  ASSERT_TRUE(batch_error.empty()) << batch_error;
  EXPECT_EQ(ingest_rc, 0);
  ASSERT_TRUE(summary.run_id.has_value());
  EXPECT_TRUE(summary.complete);
  const std::int64_t new_run = *summary.run_id;
  ASSERT_NE(new_run, old_run);
  EXPECT_TRUE(errors.empty()) << ::testing::PrintToString(errors);
  EXPECT_GT(requests.load(), 30);
  // Atomic switch: every answer names the old run or the new one, and once one
  // answer named the new run, no request started later names the old one.
  int first_new_end = INT32_MAX, olds = 0;
  for (const Seen& s : seen) {
    EXPECT_TRUE(s.run == old_run || s.run == new_run) << s.run;
    if (s.run == new_run) first_new_end = std::min(first_new_end, s.end);
    olds += s.run == old_run;
  }
  for (const Seen& s : seen)
    if (s.start > first_new_end) {
      EXPECT_EQ(s.run, new_run) << "stale run after the switch";
    }
  EXPECT_GT(olds, 0) << "no request ran while the batch was running";

  // Afterwards: the new run everywhere, the ingested trips listed, nothing stale
  // from the response caches (the rebuild did not reconstruct: no force now).
  for (auto id : ids)
    EXPECT_EQ(get_json("/api/v1/trips/" + std::to_string(id))["analysis"]["run_id"], new_run);
  EXPECT_EQ(get_json("/api/v1/trips?limit=100")["total"], 8);
  auto fb1 = get_json("/api/v1/drivers/" + driver_a_ + "/feedback");
  ASSERT_FALSE(fb1["scenes"].empty());
  EXPECT_TRUE(fb1["scenes"][0]["indicators"]["f_cmax_kn"]["driver"].is_null()) << fb1.dump();
}

TEST_F(ApiE2E, OpenApiIsServed) {
  auto j = get_json("/api/v1/openapi.json", 200, nullptr);
  EXPECT_EQ(j["openapi"], "3.0.3");
  EXPECT_TRUE(j["paths"].contains("/api/v1/drivers/{id}/feedback"));
  EXPECT_TRUE(j["paths"].contains("/api/v1/trips/{id}/series"));
}

}  // namespace
