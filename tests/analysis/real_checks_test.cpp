// The depot check list on the shared real export (tests/analysis/real_lkj.h):
// the brake test at the origin is recognised, the emergency at about 74 km/h
// fires 管压为0 once, the test after it clears 紧急制动后开车未试闸, and no
// judged item fires from the opening charging phase.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "engine/analysis/trip_analysis.h"
#include "ingest/lkj_record.h"
#include "tests/analysis/real_lkj.h"

namespace ltd::analysis {
namespace {

struct Real {
  ingest::ParsedFile file;
  TripAnalysis analysis;
};

Real analyse() {
  Real r;
  r.file = ingest::parse_lkj(ltd::testing::read_bytes(ltd::testing::real_trip_csv()));
  TripInput in;
  in.trip_id = "real";
  in.header = &r.file.header;
  in.rows = r.file.rows;
  in.no_line_reason = "no line profile for route 5";
  r.analysis = analyze_trip(in);
  return r;
}

const CheckResult& item(const TripAnalysis& a, const std::string& id) {
  for (const CheckResult& r : a.checks)
    if (r.item->id == id) return r;
  throw std::runtime_error("no item " + id);
}

TEST(RealChecks, OriginBrakeTestRecognised) {
  LTD_REQUIRE_REAL_TRIP();
  const Real r = analyse();
  const CheckResult& c = item(r.analysis, "origin_brake_test");
  EXPECT_EQ(c.status, CheckStatus::Passed) << nlohmann::json(c).dump(1);
}

TEST(RealChecks, EmergencyAt74FiresPipeEmptyOnce) {
  LTD_REQUIRE_REAL_TRIP();
  const Real r = analyse();
  const CheckResult& c = item(r.analysis, "pipe_low_moving");
  ASSERT_EQ(c.status, CheckStatus::Fired) << nlohmann::json(c).dump(1);
  ASSERT_EQ(c.hits.size(), 1u) << nlohmann::json(c).dump(1);
  EXPECT_NEAR(c.hits[0].t_s, 7202.0, 3.0);  // 19:29:03
  EXPECT_NEAR(r.analysis.timeline.speed_at(c.hits[0].t_s), 74.0, 1.5);
  EXPECT_EQ(c.hits[0].message_zh.find("管压") != std::string::npos, true);
}

TEST(RealChecks, TestAfterTheEmergencyClearsMovingOffUntested) {
  LTD_REQUIRE_REAL_TRIP();
  const Real r = analyse();
  const CheckResult& c = item(r.analysis, "emergency_stop_no_test");
  EXPECT_EQ(c.status, CheckStatus::Passed) << nlohmann::json(c).dump(1);
  // The emergency was there to be judged: one running emergency, a stop and a move-off.
  const CheckResult& e = item(r.analysis, "emergency_application");
  EXPECT_EQ(e.hits.size(), 1u) << nlohmann::json(e).dump(1);
}

TEST(RealChecks, NothingFiresFromTheChargingPhase) {
  LTD_REQUIRE_REAL_TRIP();
  const Real r = analyse();
  const ControlTimeline& tl = r.analysis.timeline;
  ASSERT_FALSE(tl.charging.empty());
  const ChargingPhase& ch = tl.charging.front();
  ASSERT_LT(ch.from_kpa, 100.0);
  int judged = 0;
  for (const CheckResult& c : r.analysis.checks) {
    for (const CheckHit& h : c.hits) {
      EXPECT_FALSE(h.t_s >= ch.t_s && h.t_s <= ch.end_t_s + 1.0)
          << c.item->id << " fires at " << h.t_s << " s, in the charging phase " << ch.t_s << "–"
          << ch.end_t_s << " s";
      // Nor before the pipe is charged at all (274 s).
      EXPECT_GT(h.t_s, 274.0) << c.item->id;
    }
    if (c.item->judged && c.status == CheckStatus::Fired) ++judged;
  }
  // Every item has a status; the record answers most of them.
  int evaluated = 0;
  for (const CheckResult& c : r.analysis.checks) evaluated += c.status != CheckStatus::Skipped;
  EXPECT_GE(evaluated, 25) << nlohmann::json(r.analysis.checks).dump(1);
  EXPECT_EQ(r.analysis.checks.size(), check_catalogue().size());
  RecordProperty("judged_items_fired", judged);
}

}  // namespace
}  // namespace ltd::analysis
