// The data-quality gate in the batch (docs/analysis.md "Quarantine"): a
// shuffled-rows export and a 总重 = 1e29 t export are quarantined with their
// reasons, listed by `score` and `trips`, and leave every other driver's
// scores exactly as they are without them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "tests/service/score_test_util.h"

namespace ltd::score_test {
namespace {

// The fixture's data rows (序号 set) in a fixed random order; header lines stay.
std::string shuffled_variant(const std::string& driver_id) {
  std::istringstream in(fixture_variant(driver_id));
  std::vector<std::string> head, data;
  for (std::string line; std::getline(in, line);)
    (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0])) ? data : head)
        .push_back(line);
  std::mt19937 rng(20);
  std::shuffle(data.begin(), data.end(), rng);
  std::string out;
  for (const auto* part : {&head, &data})
    for (const auto& l : *part) out += l + "\n";
  return out;
}

std::string huge_mass_variant(const std::string& driver_id) {
  std::string text = fixture_variant(driver_id);
  const std::string gross = "20160吨";
  const auto p = text.find(gross);
  EXPECT_NE(p, std::string::npos);
  text.replace(p, gross.size(), "1" + std::string(29, '0') + "吨");
  return text;
}

struct Store {
  TempDir dir;
  store::Store store{(dir.path() / "store.db").string()};
  explicit Store(bool with_bad) {
    ingest_fixtures(store, 2);  // drivers 2034 (4 encodings), 3000, 3001
    import_fixture_line(store);
    if (!with_bad) return;
    for (const auto& [text, name] :
         {std::pair{shuffled_variant("9001"), "shuffled.csv"},
          std::pair{huge_mass_variant("9002"), "huge_mass.csv"}}) {
      auto r = ingest::ingest_bytes(store, text, name);
      EXPECT_EQ(r.status, ingest::IngestStatus::kIngested) << name << ": " << r.error;
    }
  }
};

TEST(QualityGate, ImplausibleTripsAreQuarantinedAndMoveNoScore) {
  Store clean(false), dirty(true);
  auto& db = dirty.store.db();
  // The bad records are stored as they came (the events are never rejected).
  EXPECT_EQ(count(db, "SELECT count(*) FROM trips"), 8);
  EXPECT_GT(count(db, "SELECT count(*) FROM trips WHERE gross_t > 1e28"), 0);

  const store::BatchOptions o = test_batch_options();
  const store::BatchSummary a = store::run_batch(clean.store, o);
  const store::BatchSummary b = store::run_batch(dirty.store, o);
  EXPECT_EQ(a.trips_quarantined, 0);
  EXPECT_EQ(b.trips_ok, a.trips_ok);
  EXPECT_EQ(b.trips_failed, 0);
  ASSERT_EQ(b.trips_quarantined, 2);
  ASSERT_EQ(b.quarantined.size(), 2u);
  EXPECT_EQ(b.quarantined[0].first, 7);
  EXPECT_NE(b.quarantined[0].second.find("time goes back by more than 2 s at"), std::string::npos)
      << b.quarantined[0].second;
  EXPECT_EQ(b.quarantined[1].first, 8);
  EXPECT_NE(b.quarantined[1].second.find("总重 (gross) = 1e+29 t"), std::string::npos)
      << b.quarantined[1].second;
  EXPECT_TRUE(b.complete);

  // Not scored, in no cohort; listed by the view with the gate's JSON.
  EXPECT_EQ(count(db, "SELECT count(*) FROM current_scene_results WHERE trip_id >= 7"), 0);
  EXPECT_EQ(count(db, "SELECT count(*) FROM current_scores WHERE trip_id >= 7"), 0);
  const auto q = store::current_quarantine(db);
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[0].quality_gate["issues"][0]["check"], "time_order");
  EXPECT_EQ(q[1].quality_gate["issues"][0]["check"], "header_range");
  const auto ca = store::current_analysis(db, 8);
  ASSERT_TRUE(ca);
  EXPECT_EQ(ca->status, "quarantined");
  EXPECT_EQ(ca->analysis["quarantined"], true);
  EXPECT_EQ(ca->error.rfind("quarantined: 总重 (gross) = 1e+29 t", 0), 0u) << ca->error;

  // Every other driver's scores are exactly those of the store without them.
  const std::string scores =
      "SELECT trip_id, driver_id, profile, scene_id, cohort_size, total FROM current_scores "
      "ORDER BY trip_id, profile, scene_id";
  const auto sa = rows(clean.store.db(), scores), sb = rows(db, scores);
  ASSERT_FALSE(sa.empty());
  EXPECT_EQ(sa, sb);

  // The quarantine is part of the analysis: a second batch does nothing.
  const store::BatchSummary b2 = store::run_batch(dirty.store, o);
  EXPECT_FALSE(b2.run_id);
}

std::string run_cli(const std::string& args) {
  std::string out;
  FILE* p = ::popen((std::string(LTDSCORE_BIN) + " " + args + " 2>&1").c_str(), "r");
  if (!p) return "popen failed";
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  ::pclose(p);
  return out;
}

// The CLI on a store of only the two bad exports (quarantine costs no analysis):
// `score` reports them with reasons (text and JSON), `trips` lists them.
TEST(QualityGate, ScoreAndTripsListTheReasons) {
  TempDir dir;
  const std::string db = (dir.path() / "store.db").string();
  {
    store::Store st(db);
    ASSERT_EQ(ingest::ingest_bytes(st, shuffled_variant("9001"), "shuffled.csv").status,
              ingest::IngestStatus::kIngested);
    ASSERT_EQ(ingest::ingest_bytes(st, huge_mass_variant("9002"), "huge_mass.csv").status,
              ingest::IngestStatus::kIngested);
  }
  const std::string text = run_cli("score --db " + db + " -q");
  EXPECT_NE(text.find("quarantined\ttrip 1\ttime goes back"), std::string::npos)
      << text;
  EXPECT_NE(text.find("quarantined\ttrip 2\t总重 (gross) = 1e+29 t is outside (0, 200000] t"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("0 ok, 0 failed, 2 quarantined (not scored)"), std::string::npos) << text;
  const std::string trips = run_cli("trips --db " + db);
  EXPECT_NE(trips.find("trip 1 quarantined (not scored): time goes back"), std::string::npos)
      << trips;
  EXPECT_NE(trips.find("2 quarantined (not scored)"), std::string::npos) << trips;
  const auto tj = nlohmann::json::parse(run_cli("trips --db " + db + " --json"));
  EXPECT_EQ(tj["trips"][1]["quarantine"]["quality_gate"]["issues"][0]["check"], "header_range");
  // --json of a rebuild run: the same two, by id.
  const std::string js = run_cli("score --db " + db + " -q --json --rebuild");
  const auto j = nlohmann::json::parse(js.substr(0, js.find('\n')));
  EXPECT_EQ(j["trips_quarantined"], 2) << js;
  ASSERT_EQ(j["quarantined"].size(), 2u);
  EXPECT_EQ(j["quarantined"][1]["trip_id"], 2);
}

}  // namespace
}  // namespace ltd::score_test
