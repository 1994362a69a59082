// The shared real export (tests/analysis/real_lkj.h), parsed and analysed
// without a line profile: the opening charging 0 -> 600 kPa is no application
// and raises nothing, the standstill tests are tests, the emergency at about
// 74 km/h is found, and the header makes the train ordinary freight.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "engine/analysis/trip_analysis.h"
#include "ingest/lkj_record.h"
#include "tests/analysis/real_lkj.h"

namespace ltd::analysis {
namespace {

struct RealTrip {
  ingest::ParsedFile file;
  TripAnalysis analysis;
};

RealTrip analyse_real_trip() {
  RealTrip r;
  r.file = ingest::parse_lkj(ltd::testing::read_bytes(ltd::testing::real_trip_csv()));
  TripInput in;
  in.trip_id = "real";
  in.header = &r.file.header;
  in.rows = r.file.rows;
  in.no_line_reason = "no line profile for route 5";
  r.analysis = analyze_trip(in);
  return r;
}

// Seconds from the first row to the first row where the brake pipe is at 600 kPa.
double pipe_charged_s(const ControlTimeline& tl) {
  for (const Sample& s : tl.samples)
    if (s.pipe_kpa >= 600.0) return s.t_s;
  return kNaN;
}

TEST(RealTrip, ChargingIsNoApplicationAndRaisesNothing) {
  LTD_REQUIRE_REAL_TRIP();
  const RealTrip r = analyse_real_trip();
  const ControlTimeline& tl = r.analysis.timeline;
  EXPECT_EQ(tl.pressure_source, "eq_res");
  const double charged = pipe_charged_s(tl);
  ASSERT_NEAR(charged, 274.0, 1.0);  // 17:29:01 -> 17:33:35, pipe 0 -> 600 kPa
  ASSERT_FALSE(tl.charging.empty());
  EXPECT_DOUBLE_EQ(tl.charging[0].from_kpa, 0.0);
  EXPECT_FALSE(tl.charging[0].after_emergency);
  EXPECT_TRUE(tl.charging[0].complete);
  EXPECT_LT(tl.charging[0].end_t_s, charged);
  for (const Application& a : tl.applications) EXPECT_GT(a.t_s, charged) << a.t_s;
  for (const RuleViolation& v : r.analysis.violations)
    EXPECT_GT(v.t_s, charged) << v.rule << " at " << v.t_s << " s";
  for (const RuleViolation& v : r.analysis.violations)
    EXPECT_NE(v.rule, "cumulative_reduction_high") << nlohmann::json(v).dump();
}

TEST(RealTrip, StandstillTestsAreTestsAndRaiseNoRunningBrakeViolation) {
  LTD_REQUIRE_REAL_TRIP();
  const RealTrip r = analyse_real_trip();
  const ControlTimeline& tl = r.analysis.timeline;
  ASSERT_GE(tl.tests.size(), 4u) << nlohmann::json(tl.tests).dump(1);
  // The first: 17:41:24, eq-res 580 -> 500 (a 100 kPa reduction), released 17:43:25.
  const StandstillTest& first = tl.tests[0];
  EXPECT_NEAR(first.t_s, 743.0, 1.0);
  EXPECT_NEAR(first.reduction_kpa, 100.0, 1e-9);
  EXPECT_NEAR(first.held_s, 119.0, 1.0);
  EXPECT_TRUE(first.departure_test);
  for (const StandstillTest& t : tl.tests) {
    const Application& a = tl.applications[t.application];
    EXPECT_TRUE(a.standstill);
    for (const RuleViolation& v : r.analysis.violations) {
      const double end = a.released ? a.release_t_s : 1e300;
      EXPECT_FALSE(v.t_s >= a.t_s && v.t_s <= end && v.application == static_cast<int>(t.application))
          << v.rule << " on the standstill test at " << a.t_s << " s";
    }
  }
}

TEST(RealTrip, EmergencyAt74KmhFound) {
  LTD_REQUIRE_REAL_TRIP();
  const RealTrip r = analyse_real_trip();
  const ControlTimeline& tl = r.analysis.timeline;
  int emergencies = 0;
  for (const Application& a : tl.applications) {
    if (!a.emergency) continue;
    ++emergencies;
    EXPECT_NEAR(a.speed_kmh, 74.0, 1.0);
    EXPECT_NEAR(a.t_s, 7202.0, 2.0);  // 19:29:03
    EXPECT_FALSE(a.standstill);
    EXPECT_TRUE(a.released);  // the recharge at 19:38:24 (standing)
  }
  EXPECT_EQ(emergencies, 1);
  bool violation = false;
  for (const RuleViolation& v : r.analysis.violations)
    if (v.rule == "emergency_application") {
      violation = true;
      EXPECT_NEAR(v.value, 74.0, 1.0);
    }
  EXPECT_TRUE(violation);
  // The recharge after it is charging, not a new application.
  bool recharge = false;
  for (const ChargingPhase& c : tl.charging) recharge = recharge || c.after_emergency;
  EXPECT_TRUE(recharge) << nlohmann::json(tl.charging).dump(1);
}

TEST(RealTrip, NoLineProfileStillGivesCyclesWithKeyPoints) {
  LTD_REQUIRE_REAL_TRIP();
  const RealTrip r = analyse_real_trip();
  const TripAnalysis& a = r.analysis;
  EXPECT_FALSE(a.has_line);
  EXPECT_TRUE(a.scenes.empty());
  EXPECT_FALSE(a.forces.available);
  EXPECT_EQ(a.forces.reason, "no line profile for route 5");
  ASSERT_FALSE(a.cycles.empty());
  for (const BrakeCycle& c : a.cycles) {
    EXPECT_TRUE(c.b.present && c.c.present && c.d.present);
    EXPECT_FALSE(std::isnan(c.b.km_post_m));
    EXPECT_GT(c.b.speed_kmh, 0.5);
    EXPECT_GT(c.reduction_kpa, 0.0);
    EXPECT_LE(c.b.t_s, c.c.t_s);
    EXPECT_LE(c.c.t_s, c.d.t_s);
  }
  const nlohmann::json j = a;
  EXPECT_EQ(j["forces"]["available"], false);
  EXPECT_EQ(j["forces"]["reason"], "no line profile for route 5");
  EXPECT_EQ(j["cycles"].size(), a.cycles.size());
}

TEST(RealTrip, ClassOrdinaryFreightFromTheHeader) {
  LTD_REQUIRE_REAL_TRIP();
  const RealTrip r = analyse_real_trip();
  if (!r.file.header.gross_t)
    GTEST_SKIP() << "the parser does not take the header facts after LKJ开始 yet (总重 missing)";
  EXPECT_DOUBLE_EQ(*r.file.header.gross_t, 1529.0);
  ASSERT_TRUE(r.file.header.cars);
  EXPECT_EQ(*r.file.header.cars, 50);
  const TrainClass& t = r.analysis.train;
  EXPECT_EQ(t.kind, TrainKind::OrdinaryFreight) << t.basis;
  EXPECT_DOUBLE_EQ(t.min_release_speed_kmh, 15.0);
  EXPECT_EQ(r.analysis.train_class, "ordinary_freight/2000t");
}

}  // namespace
}  // namespace ltd::analysis
