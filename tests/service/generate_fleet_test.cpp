// End-to-end tests of `ltdscore generate`: the real binary drives the engine
// over a short test line; the output files are checked as an analyst would
// see them — parsed with ltd::ingest::parse_lkj, ingested with `ltdscore
// ingest`, compared byte for byte across runs, and their truth files read.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ingest/lkj_parser.h"

namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// A 14 km test line in docs/line-format.md form: level start, a 5 km downgrade
// of -10.5 permille (limit 80), level to the terminal; signals every ~1.6 km.
std::string test_line() {
  nlohmann::json j = {
      {"format", "ltd-line/1"},
      {"name", "gen-test"},
      {"routes", {"7"}},
      {"km_direction", "increasing"},
      {"grades",
       {{{"from_km", 100.0}, {"to_km", 105.0}, {"permille", 0.0}},
        {{"from_km", 105.0}, {"to_km", 110.0}, {"permille", -10.5}},
        {{"from_km", 110.0}, {"to_km", 114.0}, {"permille", 0.0}}}},
      {"curves", {{{"from_km", 106.0}, {"to_km", 106.8}, {"radius_m", 800.0}}}},
      {"speed_limits", {{{"from_km", 100.0}, {"to_km", 114.0}, {"limit_kmh", 80.0}}}},
  };
  nlohmann::json pts = nlohmann::json::array();
  pts.push_back({{"km", 100.5}, {"name", "甲"}, {"kind", "station"}});
  pts.push_back({{"km", 101.2}, {"name", "XI甲"}, {"kind", "signal"}});
  for (double km : {102.8, 104.4, 106.0, 107.6, 109.2, 110.8})
    pts.push_back({{"km", km}, {"name", std::to_string(static_cast<int>(km * 10) | 1)},
                   {"kind", "signal"}});
  pts.push_back({{"km", 112.2}, {"name", "X乙"}, {"kind", "signal"}});
  pts.push_back({{"km", 113.2}, {"name", "乙"}, {"kind", "station"}});
  j["points"] = pts;
  return j.dump(1);
}

class GenerateFleet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("ltd_gen_test_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    std::ofstream(*dir_ / "gen-test.json") << test_line();
    // Three drivers, one trip each (the default encoding and separator).
    rc_main_ = run(gen("main", "--drivers 3 --trips 3 --seed 5"));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string gen(const std::string& out, const std::string& extra) {
    return std::string(LTDSCORE_BIN) + " generate --quiet --line " +
           (*dir_ / "gen-test.json").string() + " --out " + (*dir_ / out).string() + " " +
           extra + " > " + (*dir_ / (out + ".json")).string();
  }
  static std::vector<fs::path> records(const std::string& out) {
    std::vector<fs::path> r;
    for (const auto& e : fs::directory_iterator(*dir_ / out))
      if (e.path().string().find(".truth.json") == std::string::npos) r.push_back(e.path());
    std::sort(r.begin(), r.end());
    return r;
  }
  static ltd::ingest::ParsedFile parse(const fs::path& p) {
    ltd::ingest::ParseOptions o;
    o.file_name = p.filename().string();
    return ltd::ingest::parse_lkj(read(p), o);
  }
  // `ltdscore ingest` of the record files into a fresh store: exit code, rows stored.
  static int ingest(const std::vector<fs::path>& files, const std::string& db,
                    nlohmann::json* out) {
    std::string cmd = std::string(LTDSCORE_BIN) + " ingest --json --db " +
                      (*dir_ / db).string();
    for (const auto& f : files) cmd += " '" + f.string() + "'";
    const fs::path o = *dir_ / (db + ".out");
    const int rc = run(cmd + " > " + o.string());
    const std::string text = read(o);
    *out = nlohmann::json::parse(text, nullptr, false);
    return rc;
  }
  static inline fs::path* dir_ = nullptr;
  static inline int rc_main_ = -1;
};

TEST_F(GenerateFleet, WritesRecordAndTruthPerTripInTheLkjNamePattern) {
  ASSERT_EQ(rc_main_, 0);
  const auto recs = records("main");
  ASSERT_EQ(recs.size(), 3u);
  for (const auto& r : recs) {
    const std::string name = r.filename().string();
    // <train>_<route>_<driver>_<n>.MMDD
    EXPECT_EQ(std::count(name.begin(), name.end(), '_'), 3) << name;
    EXPECT_EQ(name.substr(name.find('_') + 1, 2), "7_") << name;
    const std::string ext = r.extension().string();
    EXPECT_EQ(ext.size(), 5u) << name;
    EXPECT_TRUE(std::all_of(ext.begin() + 1, ext.end(), ::isdigit)) << name;
    EXPECT_TRUE(fs::exists(r.parent_path() / (r.stem().string() + ".truth.json"))) << name;
  }
}

TEST_F(GenerateFleet, RecordsIngestCleanlyWithAllRows) {
  ASSERT_EQ(rc_main_, 0);
  const auto recs = records("main");
  nlohmann::json out;
  ASSERT_EQ(ingest(recs, "main.db", &out), 0) << out.dump();
  std::size_t expected = 0;
  for (const auto& r : recs) expected += parse(r).rows.size();
  std::int64_t stored = 0;
  ASSERT_TRUE(out.contains("files")) << out.dump();
  for (const auto& f : out["files"]) {
    EXPECT_EQ(f["status"], "ingested") << f.dump();
    stored += f["rows"].get<std::int64_t>();
  }
  EXPECT_EQ(static_cast<std::size_t>(stored), expected);
  EXPECT_GT(expected, 300u);
}

TEST_F(GenerateFleet, GbkTabIsByteIdenticalForASeedAndIngests) {
  ASSERT_EQ(run(gen("gbk1", "--drivers 1 --trips 1 --seed 9 --encoding gbk --separator tab")), 0);
  ASSERT_EQ(run(gen("gbk2", "--drivers 1 --trips 1 --seed 9 --encoding gbk --separator tab")), 0);
  const auto a = records("gbk1"), b = records("gbk2");
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(a[0].filename(), b[0].filename());
  EXPECT_TRUE(read(a[0]) == read(b[0])) << "record bytes differ";
  const std::string ta = read(a[0].parent_path() / (a[0].stem().string() + ".truth.json"));
  const std::string tb = read(b[0].parent_path() / (b[0].stem().string() + ".truth.json"));
  EXPECT_TRUE(ta == tb) << "truth bytes differ";
  const auto p = parse(a[0]);
  EXPECT_EQ(p.encoding, "gb18030");
  EXPECT_EQ(p.separator, '\t');
  // Same trip, other format: the first main-fleet trip is driver 1 too, but another seed.
  nlohmann::json out;
  EXPECT_EQ(ingest(a, "gbk.db", &out), 0) << out.dump();
  EXPECT_EQ(out["files"][0]["rows"].get<std::size_t>(), p.rows.size());
}

TEST_F(GenerateFleet, RecordingQuirksAreInTheFiles) {
  ASSERT_EQ(rc_main_, 0);
  for (const auto& path : records("main")) {
    const auto f = parse(path);
    SCOPED_TRACE(path.filename().string());
    EXPECT_EQ(f.header.gross_t, 21000.0);  // nominal, never the perturbed mass
    EXPECT_EQ(f.header.pipe_standard_kpa, 600.0);
    std::optional<double> last_speed, last_pipe, last_eq, last_cyl;
    int shared_second = 0, corrections = 0, speed_rows = 0;
    std::int64_t prev_t = -1;
    std::optional<std::size_t> first_move;
    bool test_applied = false, test_released = false;
    std::vector<double> pipe_steps, cyl_steps;
    for (std::size_t i = 0; i < f.rows.size(); ++i) {
      const auto& r = f.rows[i];
      ASSERT_TRUE(r.speed_kmh && r.pipe_kpa && r.eq_res_kpa && r.cylinder_kpa && r.km_post_m);
      EXPECT_EQ(r.time_ms % 1000, 0);
      if (r.time_ms == prev_t) ++shared_second;
      prev_t = r.time_ms;
      for (double p : {*r.pipe_kpa, *r.eq_res_kpa, *r.cylinder_kpa})
        EXPECT_EQ(std::fmod(p, 10.0), 0.0) << "line " << r.line;
      if (r.event_name == "速度变化") {
        if (last_speed) {
          EXPECT_EQ(std::fabs(*r.speed_kmh - *last_speed), 2.0) << "line " << r.line;
        }
        last_speed = *r.speed_kmh;
        ++speed_rows;
      }
      if (r.event_name == "管压变化") {
        if (last_pipe) pipe_steps.push_back(std::fabs(*r.pipe_kpa - *last_pipe));
        last_pipe = *r.pipe_kpa;
      }
      if (r.event_name == "闸缸压力变化") {
        if (last_cyl) cyl_steps.push_back(std::fabs(*r.cylinder_kpa - *last_cyl));
        last_cyl = *r.cylinder_kpa;
      }
      if (r.event_name == "过机校正") {
        ++corrections;
        ASSERT_GT(i, 0u);
        const double jump = *r.km_post_m - *f.rows[i - 1].km_post_m;
        EXPECT_GE(std::fabs(jump), 1.0) << "line " << r.line;
        EXPECT_LE(std::fabs(jump), 10.0) << "line " << r.line;
      }
      if (!first_move && *r.speed_kmh > 0) {
        first_move = i;
        EXPECT_TRUE(test_applied && test_released) << "no brake test before moving";
      }
      if (!first_move && *r.eq_res_kpa <= 500 && *r.pipe_kpa <= 510) test_applied = true;
      if (!first_move && test_applied && *r.pipe_kpa >= 590) test_released = true;
    }
    EXPECT_GT(shared_second, 10);
    EXPECT_GE(corrections, 3);
    EXPECT_GT(speed_rows, 50);
    ASSERT_FALSE(pipe_steps.empty());
    ASSERT_FALSE(cyl_steps.empty());
    for (double s : pipe_steps) EXPECT_TRUE(s >= 20 && s <= 30) << s;
    for (double s : cyl_steps) EXPECT_TRUE(s >= 40 && s <= 60) << s;
    std::sort(pipe_steps.begin(), pipe_steps.end());
    EXPECT_EQ(pipe_steps[pipe_steps.size() / 2], 20.0);
  }
}

TEST_F(GenerateFleet, TruthShowsTheDriversHabits) {
  ASSERT_EQ(rc_main_, 0);
  std::map<std::string, std::vector<double>> release;  // archetype -> release speeds
  for (const auto& path : records("main")) {
    const auto t = nlohmann::json::parse(
        read(path.parent_path() / (path.stem().string() + ".truth.json")));
    EXPECT_EQ(t["record_file"], path.filename().string());
    EXPECT_TRUE(t["simulation"]["finished"].get<bool>());
    const double m = t["perturbed"]["mass_scale"];
    EXPECT_TRUE(m >= 0.98 && m <= 1.02);
    EXPECT_GT(t["max_tensile_coupler_force"]["force_kn"].get<double>(), 0.0);
    EXPECT_LT(t["max_compressive_coupler_force"]["force_kn"].get<double>(), 0.0);
    EXPECT_GE(t["max_tensile_coupler_force"]["coupler"].get<int>(), 1);
    ASSERT_FALSE(t["cycles"].empty()) << path;
    for (const auto& c : t["cycles"]) {
      if (c["recharged_before"].get<bool>()) {  // an early re-application brakes nearer the limit
        EXPECT_NEAR(c["B"]["speed_kmh"].get<double>(),
                    80.0 - t["driver"]["brake_below_limit_kmh"].get<double>(), 3.0);
      }
      if (c.contains("C") && !c.contains("exit_release"))
        release[t["driver"]["archetype"]].push_back(c["release_kmh"]);
    }
  }
  auto mean = [&](const std::string& k) {
    const auto& v = release[k];
    EXPECT_FALSE(v.empty()) << k;
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  };
  const double early = mean("early_low_release"), steady = mean("steady"),
               high = mean("high_release_heavy_eb");
  // One trip per driver here: the configured means are 29 / 42.5 / 55 km/h.
  EXPECT_LT(early + 10.0, high);
  EXPECT_LT(early, steady);
  EXPECT_LT(steady, high);
  EXPECT_LT(early, 38.0 + 2.0);
  EXPECT_GT(high, 50.0 - 2.0);
}

}  // namespace
