// `ltdscore score` / `ltdscore analyze` as processes: JSON summary, exit
// codes, kill -9 in the middle of a batch and the rerun, shards as two
// processes, and (when the generator is built) a small generated fleet.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "tests/analysis/real_lkj.h"
#include "tests/service/score_test_util.h"

namespace ltd::score_test {
namespace {

struct Result {
  int exit_code = -1;
  std::string out;
};

// Runs a shell command line, capturing stdout (stderr to a file next to the store).
Result sh(const std::string& cmd) {
  Result r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = ::pclose(p);
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string bin() { return LTDSCORE_BIN; }

struct CliFixture {
  TempDir dir;
  std::string db = (dir.path() / "store.db").string();
  std::string err = (dir.path() / "stderr.txt").string();
  explicit CliFixture(int variants) {
    store::Store s(db);
    ingest_fixtures(s, variants);
    import_fixture_line(s);
  }
  Result score(const std::string& args) {
    return sh(bin() + " score --db " + db + " " + args + " 2>>" + err);
  }
};

TEST(ScoreCli, JsonSummaryExitCodesAndIdempotence) {
  CliFixture f(0);
  {  // one trip whose header formation does not parse
    store::Store s(f.db);
    auto r = ingest::ingest_bytes(s, bad_formation_variant("5000"), "bad_formation.csv");
    ASSERT_EQ(r.status, ingest::IngestStatus::kIngested);
  }
  Result r = f.score("--jobs 2 --json");
  EXPECT_EQ(r.exit_code, 1) << r.out;  // a trip failed
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["trips_done"], 5);
  EXPECT_EQ(j["trips_ok"], 4);
  EXPECT_EQ(j["trips_failed"], 1);
  EXPECT_EQ(j["complete"], true);
  EXPECT_EQ(j["failures"][0]["trip_id"], 5);
  EXPECT_TRUE(j["refresh"]["refreshed"].get<bool>());
  for (const char* k : {"load", "analysis", "reconstruction", "write", "wall"})
    EXPECT_TRUE(j["timings_s"][k].is_number()) << k;
  // Progress went to stderr.
  EXPECT_NE(read_file(f.err).find("score: 5/5 trips (1 failed)"), std::string::npos)
      << read_file(f.err);

  Result again = f.score("--json");
  const nlohmann::json j2 = nlohmann::json::parse(again.out);
  EXPECT_TRUE(j2["run_id"].is_null());
  EXPECT_EQ(j2["trips_done"], 0);
  EXPECT_EQ(again.exit_code, 0);

  EXPECT_EQ(f.score("--shard 3/2").exit_code, 2);
  EXPECT_EQ(f.score("--since yesterday").exit_code, 2);
  for (const char* bad : {"2024-13-01", "2024-02-30", "2023-02-29", "2024-04-31", "2024-00-10"}) {
    Result r = f.score(std::string("--since ") + bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(read_file(f.err).find(std::string("--since must be an existing date YYYY-MM-DD, got \"") +
                                    bad + "\""),
              std::string::npos)
        << bad << ": " << read_file(f.err);
  }
  EXPECT_EQ(sh(bin() + " score --db " + (f.dir.path() / "none.db").string() + " 2>/dev/null")
                .exit_code,
            3);
}

TEST(ScoreCli, AnalyzeSaysWhereTheAnalysisComesFrom) {
  CliFixture f(0);
  Result before = sh(bin() + " analyze 2 --db " + f.db + " --json");
  ASSERT_EQ(before.exit_code, 0) << before.out;
  const nlohmann::json b = nlohmann::json::parse(before.out);
  EXPECT_EQ(b["source"], "computed");
  EXPECT_EQ(b["stored"], false);
  EXPECT_EQ(b["analysis"]["trip_id"], "2");
  {
    store::Store s(f.db);
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM trip_analyses"), 0);  // nothing stored
  }
  ASSERT_EQ(f.score("-q").exit_code, 0);
  Result after = sh(bin() + " analyze 2 --db " + f.db + " --json");
  ASSERT_EQ(after.exit_code, 0);
  nlohmann::json a = nlohmann::json::parse(after.out);
  EXPECT_EQ(a["source"], "projection");
  EXPECT_EQ(a["run_id"], 1);
  nlohmann::json x = a["analysis"], y = b["analysis"];
  strip_timings(x);
  strip_timings(y);
  EXPECT_EQ(x, y);  // stored = computed
  Result text = sh(bin() + " analyze 2 --db " + f.db);
  EXPECT_NE(text.out.find("trip 2: ok (projection, run 1)"), std::string::npos) << text.out;
  EXPECT_EQ(sh(bin() + " analyze 99 --db " + f.db + " 2>/dev/null").exit_code, 3);
}

TEST(ScoreCli, KillNineMidBatchThenRerunCompletes) {
  CliFixture f(6);  // 10 trips
  const std::string cmd = bin() + " score --db " + f.db + " --jobs 1 -q --trip-delay-ms 400";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait for 2 committed trips, then SIGKILL.
  std::int64_t done = 0;
  for (int i = 0; i < 600 && done < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    try {
      store::Connection c(f.db, /*read_only=*/true);
      done = count(c, "SELECT count(*) FROM trip_analyses");
    } catch (const std::exception&) {  // schema not there yet
    }
  }
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  {
    store::Store s(f.db);
    auto& db = s.db();
    EXPECT_EQ(rows(db, "PRAGMA integrity_check"), (std::vector<std::string>{"ok"}));
    const std::int64_t kept = count(db, "SELECT count(*) FROM trip_analyses");
    EXPECT_GE(kept, 2);
    EXPECT_LT(kept, 10);
    EXPECT_EQ(rows(db, "SELECT status FROM analysis_runs"),
              (std::vector<std::string>{"running"}));
    // Counters agree with the committed rows; nothing half-written.
    EXPECT_EQ(count(db, "SELECT trips_ok + trips_failed FROM analysis_runs"), kept);
    EXPECT_EQ(count(db, "SELECT count(*) FROM current_trip_analyses"), 0);
  }
  Result r = f.score("--json");
  ASSERT_EQ(r.exit_code, 0) << r.out << read_file(f.err);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["resumed"], true);
  EXPECT_EQ(j["run_id"], 1);
  EXPECT_EQ(j["trips_total"], 10);
  EXPECT_LT(j["trips_done"].get<int>(), 10);
  store::Store s(f.db);
  auto& db = s.db();
  EXPECT_EQ(rows(db, "SELECT status, trips_total, trips_ok, resumed FROM analysis_runs"),
            (std::vector<std::string>{"complete|10|10|1"}));
  EXPECT_EQ(count(db, "SELECT count(*) FROM current_trip_analyses"), 10);
  EXPECT_EQ(count(db, "SELECT count(DISTINCT trip_id) FROM trip_analyses"), 10);
}

TEST(ScoreCli, TwoShardProcessesThenRefreshOnly) {
  CliFixture one(3), split(3);
  ASSERT_EQ(one.score("-q").exit_code, 0);
  // Both shards at the same time, as two processes.
  const std::string a = bin() + " score --db " + split.db + " -q --shard 0/2";
  const std::string b = bin() + " score --db " + split.db + " -q --shard 1/2";
  Result r = sh("(" + a + " & " + b + " & wait) 2>>" + split.err + "; echo done");
  EXPECT_NE(r.out.find("done"), std::string::npos);
  Result ro = split.score("--refresh-only --json");
  ASSERT_EQ(ro.exit_code, 0) << ro.out << read_file(split.err);
  EXPECT_TRUE(nlohmann::json::parse(ro.out)["refresh"]["refreshed"].get<bool>());
  store::Store s1(one.db), s2(split.db);
  EXPECT_EQ(count(s2.db(), "SELECT count(*) FROM analysis_runs WHERE status = 'complete'"), 2);
  expect_same(current_results(s1.db()), current_results(s2.db()));
}

// A generated fleet: ingested and scored (in process, with the coarse test
// reconstruction: the production one costs minutes per passage here), then
// rebuilt from events to identical results. Generating takes minutes per trip
// on a shared machine (and `--dt 0.2` trains do not leave the first station),
// so the fleet is made beforehand and named by LTD_SCORE_FLEET:
//   ltdscore generate --demo --out /tmp/fleet && LTD_SCORE_FLEET=/tmp/fleet ltd_service_tests
TEST(ScoreCli, GeneratedFleet) {
  const char* fleet = std::getenv("LTD_SCORE_FLEET");
  if (!fleet || !*fleet)
    GTEST_SKIP() << "set LTD_SCORE_FLEET to a `ltdscore generate --out DIR` directory";
  TempDir dir;
  const std::string out = fleet, db = (dir.path() / "s.db").string();
  ASSERT_EQ(sh("cd " + out + " && " + bin() + " ingest $(ls | grep -v '\\.truth\\.json$') --db " +
               db + " -q >/dev/null")
                .exit_code,
            0);
  ASSERT_EQ(sh(bin() + " line import " + LTD_SOURCE_DIR + "/data/lines/daqin-demo.json --db " +
               db + " >/dev/null")
                .exit_code,
            0);
  store::Store s(db);
  const std::int64_t trips = count(s.db(), "SELECT count(*) FROM trips");
  ASSERT_GT(trips, 0);
  const store::BatchSummary b = store::run_batch(s, test_batch_options(2));
  EXPECT_EQ(b.trips_ok, trips) << (b.failures.empty() ? "" : b.failures[0].second);
  // The demo line has two long downgrades; the generated trips run them both.
  EXPECT_GE(count(s.db(), "SELECT count(*) FROM current_scene_results WHERE "
                          "reconstruction_ok = 1 AND f_cmax_kn > 0"),
            trips);
  EXPECT_GT(count(s.db(), "SELECT count(*) FROM current_key_points"), 0);
  EXPECT_GT(count(s.db(), "SELECT count(*) FROM current_scores"), 0);
  const CurrentResults before = current_results(s.db());
  store::BatchOptions r = test_batch_options(1);
  r.rebuild = true;
  const store::BatchSummary rb = store::run_batch(s, r);
  EXPECT_EQ(rb.trips_done, trips);
  expect_same(before, current_results(s.db()));
}

}  // namespace
}  // namespace ltd::score_test

namespace ltd::score_test {
namespace {

// A line for the real export's route 5: flat but for a -8 ‰ downgrade from
// km 20 to 24 (the record passes it at 56-73 km/h around 19:03-19:08).
constexpr const char* kRoute5Line = R"({
  "format": "ltd-line/1", "name": "route5-test", "routes": ["5"],
  "km_direction": "increasing", "origin_km": 0.0,
  "grades": [{"from_km": 0.0, "to_km": 20.0, "permille": 0.0},
             {"from_km": 20.0, "to_km": 24.0, "permille": -8.0},
             {"from_km": 24.0, "to_km": 200.0, "permille": 0.0}],
  "curves": [], "speed_limits": [{"from_km": 0.0, "to_km": 200.0, "limit_kmh": 85}],
  "points": []
})";

TEST(ScoreCli, RealTripScoredWithoutALineAndAgainOnceItIsImported) {
  LTD_REQUIRE_REAL_TRIP();
  TempDir dir;
  const std::string db = (dir.path() / "store.db").string();
  const std::string err = " 2>>" + (dir.path() / "stderr.txt").string();
  ASSERT_EQ(sh(bin() + " ingest " + testing::real_trip_csv().string() + " --db " + db + err)
                .exit_code,
            0);
  Result r = sh(bin() + " score --db " + db + " --json" + err);
  ASSERT_EQ(r.exit_code, 0) << r.out << read_file(dir.path() / "stderr.txt");
  nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["trips_ok"], 1);
  EXPECT_EQ(j["trips_failed"], 0);
  EXPECT_EQ(j["trips_without_line"], 1);

  Result a = sh(bin() + " analyze 1 --db " + db + " --json" + err);
  ASSERT_EQ(a.exit_code, 0) << a.out;
  nlohmann::json out = nlohmann::json::parse(a.out);
  EXPECT_EQ(out["source"], "projection");
  EXPECT_EQ(out["status"], "ok");
  const nlohmann::json& an = out["analysis"];
  EXPECT_EQ(an["forces"]["available"], false);
  EXPECT_EQ(an["forces"]["reason"], "no line profile for route 5");
  EXPECT_TRUE(an["scenes"].empty());
  EXPECT_FALSE(an["cycles"].empty());
  // Charging 0 -> 600 kPa over the first 274 s: no application, no violation.
  for (const auto& ap : an["timeline"]["applications"]) EXPECT_GT(ap["t_s"].get<double>(), 274.0);
  for (const auto& v : an["violations"]) EXPECT_GT(v["t_s"].get<double>(), 274.0) << v.dump();
  int emergencies = 0;
  for (const auto& ap : an["timeline"]["applications"])
    if (ap["emergency"].get<bool>()) {
      ++emergencies;
      EXPECT_NEAR(ap["speed_kmh"].get<double>(), 74.0, 1.0);
    }
  EXPECT_EQ(emergencies, 1);
  if (an["train"]["gross_t"].is_number()) {  // the header facts after LKJ开始 parsed
    EXPECT_EQ(an["train"]["class"], "ordinary_freight");
    EXPECT_EQ(an["train"]["gross_t"], 1529.0);
    EXPECT_EQ(an["train"]["cars"], 50);
  }
  {
    store::Store s(db);
    EXPECT_GT(count(s.db(), "SELECT count(*) FROM current_key_points WHERE scene_id = ''"), 0);
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM current_scores"), 0);  // not ranked
  }

  // The line for route 5 is imported: the next `score` analyses the trip again.
  const fs::path line = dir.path() / "route5.json";
  {
    std::ofstream(line) << kRoute5Line;
  }
  ASSERT_EQ(sh(bin() + " line import " + line.string() + " --db " + db + err).exit_code, 0);
  r = sh(bin() + " score --db " + db + " --json" + err);
  ASSERT_EQ(r.exit_code, 0) << r.out << read_file(dir.path() / "stderr.txt");
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["trips_done"], 1);
  EXPECT_EQ(j["trips_ok"], 1);
  EXPECT_EQ(j["trips_without_line"], 0);
  out = nlohmann::json::parse(sh(bin() + " analyze 1 --db " + db + " --json" + err).out);
  if (out["analysis"]["train"]["gross_t"].is_number()) {  // a consist from 总重 / 辆数
    EXPECT_EQ(out["analysis"]["forces"]["available"], true) << out["analysis"]["forces"].dump();
  } else {  // the line is there; what is missing now is the consist
    EXPECT_EQ(out["analysis"]["forces"]["reason"],
              "no formation and no 总重/辆数 in the header: no reconstruction");
  }
  EXPECT_FALSE(out["analysis"].contains("cycles"));
  ASSERT_EQ(out["analysis"]["scenes"].size(), 1u);
  EXPECT_EQ(out["analysis"]["scenes"][0]["scene"]["id"], "route5-test:20.000-24.000");
  store::Store s(db);
  EXPECT_EQ(count(s.db(), "SELECT count(*) FROM current_key_points WHERE scene_id = ''"), 0);
  EXPECT_EQ(count(s.db(), "SELECT count(*) FROM current_trip_analyses WHERE line_name = "
                          "'route5-test'"),
            1);
  EXPECT_EQ(count(s.db(), "SELECT count(*) FROM current_scene_results"), 1);
}

}  // namespace
}  // namespace ltd::score_test

namespace ltd::score_test {
namespace {

// A --profile file that is not JSON: the message named neither the file nor
// anything but nlohmann's position ("parse error at line 2, column 3").
TEST(ScoreCli, ProfileErrorsNameTheFile) {
  TempDir dir;
  const std::string db = (dir.path() / "s.db").string();
  { store::Store s(db); }
  const std::string bad = (dir.path() / "bad profile.json").string();
  auto write_file = [](const std::string& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
  };
  write_file(bad, "{\"name\": \"mine\",\n  \"w_f\": }\n");
  Result r = sh(bin() + " score --db " + db + " --profile '" + bad + "' -q 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(bad + ": not valid JSON: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("line 2, column"), std::string::npos) << r.out;
  // Valid JSON, invalid profile: the file is named too.
  write_file(bad, "{\"name\": \"mine\", \"w_f\": \"x\"}");
  r = sh(bin() + " score --db " + db + " --profile '" + bad + "' -q 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_EQ(r.out.rfind("ltdscore score: error: " + bad + ": ", 0), 0u) << r.out;
}

}  // namespace
}  // namespace ltd::score_test
