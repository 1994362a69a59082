// The data-quality gate (engine/analysis/record_quality.h): the fixture and the
// real export pass; shuffled rows, impossible speed changes, header facts
// outside physical ranges and oversize formations are caught with reasons.
#include "engine/analysis/record_quality.h"
#include "ingest/lkj_parser.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>

#include "tests/analysis/real_lkj.h"

namespace ltd::analysis {
namespace {

ingest::ParsedFile fixture() {
  return ingest::parse_lkj(ltd::testing::read_bytes(std::filesystem::path(LTD_SOURCE_DIR) /
                                                    "tests/fixtures/lkj/trip_utf8.csv"));
}

bool has(const std::vector<QualityIssue>& v, const std::string& check) {
  return std::any_of(v.begin(), v.end(), [&](const QualityIssue& q) { return q.check == check; });
}

TEST(RecordQuality, FixturePasses) {
  const auto f = fixture();
  ASSERT_GT(f.rows.size(), 40u);
  const auto issues = check_record_quality(f.header, f.rows);
  EXPECT_TRUE(issues.empty()) << issues.front().message;
}

TEST(RecordQuality, RealExportPasses) {
  LTD_REQUIRE_REAL_TRIP();
  const auto f = ingest::parse_lkj(ltd::testing::read_bytes(ltd::testing::real_trip_csv()));
  ASSERT_GT(f.rows.size(), 1000u);
  const auto issues = check_record_quality(f.header, f.rows);
  EXPECT_TRUE(issues.empty()) << issues.front().message;
}

TEST(RecordQuality, ShuffledRowsBreakTimeOrder) {
  auto f = fixture();
  std::mt19937 rng(20);
  std::shuffle(f.rows.begin(), f.rows.end(), rng);
  const auto issues = check_record_quality(f.header, f.rows);
  ASSERT_TRUE(has(issues, "time_order"));
  EXPECT_NE(issues.front().message.find("time goes back by more than 2 s"), std::string::npos)
      << issues.front().message;
  EXPECT_GT(issues.front().line, 0);
}

TEST(RecordQuality, JitterAndOneClockCorrectionAreAllowed) {
  auto f = fixture();
  f.rows[10].time_ms = f.rows[9].time_ms - 1500;  // within the 2 s recording jitter
  f.rows[20].time_ms = f.rows[19].time_ms - 3600'000;  // one clock step back
  EXPECT_FALSE(has(check_record_quality(f.header, f.rows), "time_order"));
}

TEST(RecordQuality, SpeedChangesNoTrainMakes) {
  auto f = fixture();
  // 0 -> 80 -> 0 km/h within 2 s, at three places.
  int changed = 0;
  for (std::size_t i = 5; i < f.rows.size() && changed < 3; i += 12, ++changed)
    f.rows[i].speed_kmh = 80.0;
  const auto issues = check_record_quality(f.header, f.rows);
  ASSERT_TRUE(has(issues, "speed_change"));
  // One spike (a wheel-slide reading) is allowed.
  auto g = fixture();
  g.rows[5].speed_kmh = 80.0;
  EXPECT_FALSE(has(check_record_quality(g.header, g.rows), "speed_change"));
  g.rows[6].speed_kmh = -4.0;
  EXPECT_TRUE(has(check_record_quality(g.header, g.rows), "speed_range"));
}

TEST(RecordQuality, HeaderFactsOutsidePhysicalRanges) {
  auto f = fixture();
  f.header.gross_t = 1e29;
  auto issues = check_record_quality(f.header, f.rows);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].check, "header_range");
  EXPECT_NE(issues[0].message.find("总重 (gross) = 1e+29 t is outside (0, 200000] t"),
            std::string::npos)
      << issues[0].message;
  f.header.gross_t = 20160.0;
  f.header.cars = 1'000'000;
  f.header.pipe_standard_kpa = 6000.0;
  issues = check_record_quality(f.header, f.rows);
  EXPECT_EQ(issues.size(), 2u);
}

TEST(RecordQuality, FormationLargerThanAnyTrain) {
  auto f = fixture();
  std::string formation = "HXD1";
  for (int i = 0; i < 12; ++i) formation += " + 99999*C80";
  f.header.formation = formation;
  auto issues = check_record_quality(f.header, f.rows);
  ASSERT_TRUE(has(issues, "formation_size"));
  // A formation that merely does not parse is the analysis' failure, not the gate's.
  f.header.formation = "NOPE×3";
  EXPECT_TRUE(check_record_quality(f.header, f.rows).empty());
}

}  // namespace
}  // namespace ltd::analysis
