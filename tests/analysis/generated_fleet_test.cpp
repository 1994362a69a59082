// End to end against the synthetic fleet generator: `ltdscore generate` writes
// LKJ exports and their truth files; the analysis of each export must find
// every application and the key points of every truth cycle (speed within
// 1 km/h, position within 50 m, reduction within 10 kPa).
//
// By default the suite generates 3 trips. LTD_ANALYSIS_FLEET=DIR runs the same
// checks on every export of an existing `ltdscore generate --out DIR` fleet
// instead (opt-in, e.g. the 200-trip benchmark fleet: ~4 min on one core):
//   LTD_ANALYSIS_FLEET=/tmp/f200 ./build/tests/ltd_analysis_tests --gtest_filter='GeneratedFleet.*'
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

#include "engine/analysis/trip_analysis.h"
#include "engine/catalogue.h"
#include "engine/consist.h"
#include "ingest/lkj_parser.h"
#include "service/store/lines.h"
#include "tests/read_file.h"

namespace ltd::analysis {
namespace {

namespace fs = std::filesystem;

using ltd::testutil::slurp;

class GeneratedFleet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (const char* fleet = std::getenv("LTD_ANALYSIS_FLEET"); fleet && *fleet) {
      dir_ = fleet;
      external_ = true;
      status_ = fs::is_directory(dir_) ? 0 : -1;
      return;
    }
    dir_ = fs::temp_directory_path() / ("ltd_analysis_fleet_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    const std::string cmd = std::string(LTDSCORE_BIN) +
                            " generate --line daqin-demo --trips 3 --drivers 3 --threads 2 "
                            "--quiet --out " + dir_.string();
    status_ = std::system(cmd.c_str());
  }
  static void TearDownTestSuite() {
    if (!external_) fs::remove_all(dir_);
  }
  // The records of the fleet (not the truth files), sorted.
  static std::vector<fs::path> records() {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const fs::path truth = e.path().parent_path() / (e.path().stem().string() + ".truth.json");
      if (!e.path().string().ends_with(".truth.json") && fs::exists(truth)) out.push_back(e.path());
    }
    std::sort(out.begin(), out.end());
    return out;
  }
  // 3 generated here, or every record of the external fleet.
  static void expect_record_count(std::size_t n) {
    if (external_) {
      EXPECT_GT(n, 0u);
    } else {
      EXPECT_EQ(n, 3u);
    }
  }
  // One record of the fleet: its name, its truth file and the parsed export.
  struct Record {
    std::string name;
    nlohmann::json truth;
    ingest::ParsedFile parsed;
  };
  static Record load(const fs::path& record) {
    Record r;
    r.name = record.filename().string();
    r.truth = nlohmann::json::parse(slurp(dir_ / (r.name.substr(0, r.name.rfind('.')) + ".truth.json")));
    ingest::ParseOptions po;
    po.file_name = r.name;
    r.parsed = ingest::parse_lkj(slurp(record), po);
    return r;
  }
  static inline fs::path dir_;
  static inline int status_ = -1;
  static inline bool external_ = false;
};

// The daqin-demo profile as the analysis sees it: engine line and km-post frame.
struct DemoLine {
  engine::LineProfile line;
  KmPostFrame frame;
  // The analysis input of one parsed record file on this line.
  TripInput input(const std::string& name, const ingest::ParsedFile& parsed) const {
    TripInput in;
    in.trip_id = name;
    in.header = &parsed.header;
    in.rows = parsed.rows;
    in.line = &line;
    in.line_id = "daqin-demo";
    in.frame = frame;
    return in;
  }
};
DemoLine demo_line() {
  const auto def = store::parse_line_json(
      slurp(fs::path(LTD_SOURCE_DIR) / "data/lines/daqin-demo.json"), "daqin-demo");
  const auto travel = store::to_travel(def);
  DemoLine d{store::to_engine_profile(travel), {}};
  d.frame.origin_km_post_m = travel.origin_km * 1000.0;
  d.frame.direction = travel.direction == store::KmDirection::kIncreasing ? 1 : -1;
  return d;
}

TEST_F(GeneratedFleet, KeyPointsMatchTheTruth) {
  ASSERT_EQ(status_, 0) << "ltdscore generate failed";
  const DemoLine demo = demo_line();

  int files = 0, cycles_checked = 0;
  for (const fs::path& record : records()) {
    const std::string name = record.filename().string();
    const fs::path truth_path = dir_ / (name.substr(0, name.rfind('.')) + ".truth.json");
    SCOPED_TRACE(name);
    ++files;
    const auto truth = nlohmann::json::parse(slurp(truth_path));
    ingest::ParseOptions po;
    po.file_name = name;
    const auto parsed = ingest::parse_lkj(slurp(record), po);
    const auto a = analyze_trip(demo.input(name, parsed));

    // Every application of the driver found, none invented.
    int truth_apps = 0, truth_tests = 0;
    for (const auto& op : truth["operations"]) {
      const std::string kind = op["kind"];
      const bool additional = op.contains("additional") && op["additional"].is_boolean() &&
                              op["additional"].get<bool>();
      if ((kind == "service" && !additional) || kind == "emergency") ++truth_apps;
      if (kind == "service" && op.value("reason", "") == "brake_test") ++truth_tests;
    }
    int tests = 0;
    for (const auto& ap : a.timeline.applications) tests += ap.standstill;
    EXPECT_EQ(static_cast<int>(a.timeline.applications.size()), truth_apps);
    EXPECT_EQ(tests, truth_tests);

    // Every truth cycle matched by the detected cycle with the nearest B.
    std::vector<const BrakeCycle*> found;
    for (const auto& sc : a.scenes) {
      for (const auto& c : sc.cycles) found.push_back(&c);
    }
    EXPECT_EQ(found.size(), truth["cycles"].size());
    for (const auto& tc : truth["cycles"]) {
      const double b_km = tc["B"]["device_km"].get<double>() * 1000.0;
      const BrakeCycle* best = nullptr;
      for (const auto* c : found) {
        if (!best || std::abs(c->b.km_post_m - b_km) < std::abs(best->b.km_post_m - b_km)) {
          best = c;
        }
      }
      ASSERT_NE(best, nullptr);
      ++cycles_checked;
      EXPECT_NEAR(best->b.km_post_m, b_km, 50.0);
      EXPECT_NEAR(best->b.speed_kmh, tc["B"]["speed_kmh"].get<double>(), 1.0);
      EXPECT_NEAR(best->c.km_post_m, tc["C"]["device_km"].get<double>() * 1000.0, 50.0);
      EXPECT_NEAR(best->c.speed_kmh, tc["C"]["speed_kmh"].get<double>(), 1.0);
      EXPECT_NEAR(best->reduction_kpa, tc["reduction_kpa"].get<double>(), 10.0);
      std::printf("%s B %.0f/%.0f m %.1f/%.1f km/h  C %.0f/%.0f m %.1f/%.1f km/h  P %.0f/%.0f\n",
                  name.c_str(), best->b.km_post_m, b_km, best->b.speed_kmh,
                  tc["B"]["speed_kmh"].get<double>(), best->c.km_post_m,
                  tc["C"]["device_km"].get<double>() * 1000.0, best->c.speed_kmh,
                  tc["C"]["speed_kmh"].get<double>(), best->reduction_kpa,
                  tc["reduction_kpa"].get<double>());
    }
  }
  expect_record_count(static_cast<std::size_t>(files));
  EXPECT_GT(cycles_checked, 0);
}

// Reconstruction of the scenes of every generated trip with its formation (the
// generator perturbs mass, resistance and brake efficiency per trip, and the
// header says only the nominal facts): mean speed error within the published
// 2 km/h per scene (ltd-model §10), and the maximum tensile and compressive
// coupler forces within 15 % of the simulated truth of the same scene.
TEST_F(GeneratedFleet, ReconstructsGeneratedTrips) {
  ASSERT_EQ(status_, 0) << "ltdscore generate failed";
  const DemoLine demo = demo_line();
  const std::vector<fs::path> fleet = records();
  expect_record_count(fleet.size());
  int scenes_checked = 0, scenes_within = 0;
  double worst_tensile = 0.0, worst_compressive = 0.0, worst_speed = 0.0;  // relative, km/h
  for (const auto& record : fleet) {
    const Record rec = load(record);
    const std::string& name = rec.name;
    const auto& truth = rec.truth;
    const auto& parsed = rec.parsed;
    SCOPED_TRACE(name);
    engine::TrainSetup setup;
    setup.consist = engine::parse_formation(truth["formation"].get<std::string>(),
                                            engine::Catalogue::builtin());
    TripInput in = demo.input(name, parsed);
    in.train = &setup;
    const auto a = analyze_trip(in, AnalysisOptions{});
    ASSERT_FALSE(a.scenes.empty());
    for (const auto& sc : a.scenes) {
      SCOPED_TRACE(sc.scene.id);
      if (!sc.passage.complete) continue;
      ASSERT_TRUE(sc.reconstruction.has_value());
      const auto& r = *sc.reconstruction;
      ASSERT_TRUE(r.ok) << r.error;
      const nlohmann::json* ts = nullptr;
      for (const auto& t : truth["scenes"])
        if (t["id"] == sc.scene.id) ts = &t;
      ASSERT_NE(ts, nullptr) << "no truth for the scene";
      const double t_ten = (*ts)["max_tensile_coupler_force"]["force_kn"].get<double>();
      const double t_com = (*ts)["max_compressive_coupler_force"]["force_kn"].get<double>();
      std::printf("%s %s: error %.2f (before calibration %.2f) km/h, tensile %.0f/%.0f kN, "
                  "compressive %.0f/%.0f kN, mass %.3f (truth %.3f), %.2f s\n",
                  name.c_str(), sc.scene.id.c_str(), r.speed_error_mean_kmh,
                  r.error_before_calibration_kmh, r.max_tensile.force_kn, t_ten,
                  r.max_compressive.force_kn, t_com, r.mass_scale,
                  truth["perturbed"]["mass_scale"].get<double>(), r.wall_s);
      EXPECT_LE(r.speed_error_mean_kmh, 2.0);
      EXPECT_NEAR(r.max_tensile.force_kn, t_ten, 0.15 * std::abs(t_ten));
      EXPECT_NEAR(r.max_compressive.force_kn, t_com, 0.15 * std::abs(t_com));
      const double dt = std::abs(r.max_tensile.force_kn / t_ten - 1.0);
      const double dc = std::abs(r.max_compressive.force_kn / t_com - 1.0);
      worst_tensile = std::max(worst_tensile, dt);
      worst_compressive = std::max(worst_compressive, dc);
      worst_speed = std::max(worst_speed, r.speed_error_mean_kmh);
      scenes_within += dt <= 0.15 && dc <= 0.15 && r.speed_error_mean_kmh <= 2.0;
      EXPECT_GT(r.w_t_kwh, 0.0);
      EXPECT_FALSE(r.series.t_s.empty());
      EXPECT_EQ(r.worst.coupler_force_kn.size(), setup.consist.vehicles.size() - 1);
      ++scenes_checked;
    }
  }
  std::printf("%d of %d scenes within the limits; worst |error|: tensile %.1f %%, compressive "
              "%.1f %%, mean speed %.2f km/h\n",
              scenes_within, scenes_checked, 100.0 * worst_tensile, 100.0 * worst_compressive,
              worst_speed);
  EXPECT_GE(scenes_checked, 4);
}

// The depot check list on the generated fleet: every habit the generator
// gives a driver that its truth shows acted out fires the item it should
// (a release below the class's limit 货车低速缓解, a re-application before the
// recharge recharge_incomplete, electric braking at full level eb_full_level),
// an item of ours or the list fires only with its act in the truth, and the
// steady driver fires none of the handling items.
TEST_F(GeneratedFleet, HabitsShowAsTheirItems) {
  ASSERT_EQ(status_, 0) << "ltdscore generate failed";
  const DemoLine demo = demo_line();
  int steady = 0, acted = 0;
  for (const fs::path& record : records()) {
    const Record rec = load(record);
    const std::string& name = rec.name;
    const auto& truth = rec.truth;
    SCOPED_TRACE(name);
    const auto a = analyze_trip(demo.input(name, rec.parsed));
    auto status = [&](const std::string& id) {
      for (const CheckResult& c : a.checks)
        if (c.item->id == id) return std::string(to_string(c.status));
      return std::string("absent");
    };
    // What the truth shows the driver did.
    const double limit = a.train.min_release_speed_kmh;
    bool low_release = false, early_reapply = false, full_eb = false;
    for (const auto& c : truth["cycles"]) {
      // 1 km/h margin: the record's release row is written on the 2 km/h speed step.
      if (c["release_kmh"].is_number() && c["release_kmh"].get<double>() < limit - 1.0)
        low_release = true;
      if (c.contains("recharged_before") && c["recharged_before"].is_boolean() &&
          !c["recharged_before"].get<bool>())
        early_reapply = true;
    }
    for (const auto& op : truth["operations"])
      if (op["kind"] == "electric_brake" && op.contains("level") && op["level"].is_number() &&
          op["level"].get<double>() >= 0.985)
        full_eb = true;
    std::printf("%s (%s): release below %.0f %d -> %s, early re-application %d -> %s, full EB %d -> %s\n",
                name.c_str(), truth["driver"]["archetype"].get<std::string>().c_str(), limit,
                low_release, status("release_speed_low").c_str(), early_reapply,
                status("recharge_incomplete").c_str(), full_eb, status("eb_full_level").c_str());
    if (low_release) {
      EXPECT_EQ(status("release_speed_low"), "fired");
    }
    if (early_reapply) {
      EXPECT_EQ(status("recharge_incomplete"), "fired");
    }
    if (full_eb) {
      EXPECT_EQ(status("eb_full_level"), "fired");
    }
    acted += low_release + early_reapply + full_eb;
    // Nothing the driver did not do: a release the truth has above the limit + 1
    // never fires it, and no emergency in the truth means no emergency item.
    bool truth_emergency = false;
    for (const auto& op : truth["operations"]) truth_emergency |= op["kind"] == "emergency";
    if (!truth_emergency) {
      EXPECT_EQ(status("emergency_application"), "passed");
      EXPECT_EQ(status("pipe_low_moving"), "passed");
    }
    bool any_below = false;
    for (const auto& c : truth["cycles"])
      any_below |= c["release_kmh"].is_number() && c["release_kmh"].get<double>() < limit + 1.0;
    if (!any_below) {
      EXPECT_EQ(status("release_speed_low"), "passed");
    }
    if (truth["driver"]["archetype"].get<std::string>().rfind("steady", 0) == 0) {
      ++steady;
      for (const CheckResult& c : a.checks) {
        if (std::string(c.item->group) != "handling") continue;
        EXPECT_NE(c.status, CheckStatus::Fired)
            << c.item->id << " fired for the steady driver: " << nlohmann::json(c).dump();
      }
      EXPECT_EQ(status("release_speed_low"), "passed");
      EXPECT_EQ(status("recharge_incomplete"), "passed");
    }
  }
  EXPECT_GT(steady, 0) << "the fleet has no steady driver";
  EXPECT_GT(acted, 0) << "no habit acted out in the fleet's truth";
}

}  // namespace
}  // namespace ltd::analysis
