// Brake-pipe charging and standstill brake tests (docs/analysis.md §1): a pipe
// charged from low pressure (at the start of the record, after an emergency)
// is no brake application; a standstill test is a test, with what it shows,
// and raises no running-brake violation.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "engine/analysis/checks.h"
#include "engine/analysis/rules.h"
#include "engine/analysis/timeline.h"
#include "tests/analysis/former_rules.h"
#include "tests/analysis/trip_script.h"

namespace ltd::analysis {
namespace {

using testing::former_rules;

using testing::TripScript;

ControlTimeline timeline(const TripScript& k) {
  analysis::TripHeader h;
  h.pipe_standard_kpa = 600;
  return build_timeline(h, k.rows);
}

// Rows at one time: eq-res and pipe as given (the pipe lags while charging).
void set(TripScript& k, double eq, double pipe, const char* event = "管压变化") {
  k.eq = eq;
  k.pipe = pipe;
  k.row(event);
}

// The pipe recharged from `from` in `step` kPa rows `dt` s apart while the
// eq-res stays at `eq`, up to at most 580 kPa (its last step not written).
void recharge_pipe(TripScript& k, double eq, double from, double step, double dt) {
  for (double pipe = from; pipe <= 580.0; pipe += step) {
    k.advance(dt);
    set(k, eq, pipe);
  }
}

// A record that opens on an empty pipe: eq-res 0 -> 580 in 40 kPa rows 1 s apart
// (the last 20 kPa is never written, as in the real export), the pipe lagging
// to 600 over minutes; then a standstill test 580 -> 500 held 90 s, recharge,
// departure and one running application of 60 kPa released at 40 km/h.
TripScript charging_start_trip() {
  TripScript k;
  k.rows.clear();
  k.eq = 0;
  k.pipe = 0;
  k.row("定量记录");
  for (double p = 40; p <= 580; p += 40) {
    k.advance(1.0);
    set(k, std::min(p, 580.0), std::max(0.0, p - 300), "均缸压力变化");
  }
  set(k, 580, 300);
  recharge_pipe(k, 580, 320, 20, 12.0);
  k.advance(12.0);
  set(k, 580, 600);
  k.advance(120.0);
  // Standstill test: 580 -> 540 -> 500, held 90 s, released.
  set(k, 540, 530, "均缸压力变化");
  k.advance(2.0);
  set(k, 500, 490, "均缸压力变化");
  k.advance(90.0);
  k.release();
  k.advance(300.0);  // recharged before departure (no recharge_incomplete)
  k.depart(60, 50);
  k.apply(60);
  k.advance_to_speed(40, -0.2);
  k.release();
  k.advance(30.0);
  return k;
}

TEST(Charging, PipeChargedFromEmptyAtTheStartIsNoApplication) {
  const TripScript k = charging_start_trip();
  const ControlTimeline tl = timeline(k);
  ASSERT_EQ(tl.charging.size(), 1u) << nlohmann::json(tl).dump(1);
  const ChargingPhase& c = tl.charging[0];
  EXPECT_EQ(c.start_row, 0u);
  EXPECT_DOUBLE_EQ(c.from_kpa, 0.0);
  EXPECT_DOUBLE_EQ(c.to_kpa, 580.0);
  EXPECT_TRUE(c.complete);
  EXPECT_FALSE(c.after_emergency);
  // The standstill test and the running application, nothing in the charging.
  ASSERT_EQ(tl.applications.size(), 2u) << nlohmann::json(tl.applications).dump(1);
  for (const Application& a : tl.applications) EXPECT_GT(a.t_s, c.end_t_s);
  const Application& test = tl.applications[0];
  EXPECT_TRUE(test.standstill);
  EXPECT_NEAR(test.reduction_kpa, 100.0, 1e-9);
  EXPECT_NEAR(test.held_s, 90.0, 1.0);
  EXPECT_FALSE(tl.applications[1].standstill);
  EXPECT_NEAR(tl.applications[1].reduction_kpa, 60.0, 1e-9);
  EXPECT_NEAR(tl.applications[1].release_speed_kmh, 40.0, 1.5);

  ASSERT_EQ(tl.tests.size(), 1u);
  EXPECT_EQ(tl.tests[0].application, 0u);
  EXPECT_EQ(tl.tests[0].kind, "reduction");
  EXPECT_TRUE(tl.tests[0].departure_test);  // >= 100 kPa held >= 60 s
  EXPECT_TRUE(check_rules(tl).empty()) << nlohmann::json(check_rules(tl)).dump(1);
}

TEST(Charging, WithoutTheChargingRuleTheStartWouldBeA600KpaApplication) {
  // The same record read with charging off (threshold beyond any pressure):
  // the opening is then the 600 kPa "application" of the old reading, which
  // shows the test above is about the charging rule and nothing else.
  const TripScript k = charging_start_trip();
  analysis::TripHeader h;
  TimelineOptions o;
  o.charging_below_standard_kpa = 1e9;  // level -inf: never charging
  const ControlTimeline tl = build_timeline(h, k.rows, o);
  ASSERT_FALSE(tl.applications.empty());
  EXPECT_EQ(tl.applications[0].start_row, 0u);
  EXPECT_NEAR(tl.applications[0].reduction_kpa, 600.0, 1e-9);
  EXPECT_TRUE(tl.charging.empty());
}

TEST(Charging, RechargeAfterAnEmergencyIsNoApplication) {
  TripScript k;
  k.depart(60);
  k.advance(20.0);
  // Emergency: the pipe vents in a second, the eq-res follows slowly.
  set(k, 580, 400);
  set(k, 570, 150);
  k.advance(1.0);
  set(k, 560, 0);
  k.advance_to_speed(0, -1.0);
  for (double p = 520; p >= 0; p -= 40) {
    k.advance(3.0);
    set(k, std::max(p, 0.0), 0, "均缸压力变化");
  }
  k.advance(300.0);
  // Recharge: eq-res 0 -> 600 in 10 s, the pipe 0 -> 600 over two minutes
  // with a plateau at 580 for a minute.
  for (double p = 60; p <= 600; p += 60) {
    set(k, p, std::max(0.0, p - 400), "均缸压力变化");
    k.advance(1.0);
  }
  recharge_pipe(k, 600, 240, 40, 10.0);
  k.advance(60.0);
  set(k, 600, 600);
  k.advance(30.0);
  const ControlTimeline tl = timeline(k);
  ASSERT_EQ(tl.applications.size(), 1u) << nlohmann::json(tl.applications).dump(1);
  const Application& e = tl.applications[0];
  EXPECT_TRUE(e.emergency);
  EXPECT_FALSE(e.standstill);
  EXPECT_NEAR(e.speed_kmh, 60.0, 1.0);
  EXPECT_TRUE(e.released);
  ASSERT_EQ(tl.charging.size(), 1u);
  EXPECT_TRUE(tl.charging[0].after_emergency);
  EXPECT_DOUBLE_EQ(tl.charging[0].t_s, e.release_t_s);
  const auto v = former_rules(check_rules(tl));
  std::vector<std::string> rules;
  for (const auto& x : v) rules.push_back(x.rule);
  // The emergency and the empty pipe while still rolling; nothing from the recharge.
  std::sort(rules.begin(), rules.end());  // both at the emergency's row
  EXPECT_EQ(rules, (std::vector<std::string>{"emergency_application", "pipe_low_moving"}))
      << nlohmann::json(v).dump(1);
}

TEST(Charging, PipeOnlyRecordRechargedToAPlateauEndsTheEmergency) {
  // No eq-res column: the pipe is read. After the emergency it recharges to
  // 580 kPa and stays there (its last step is not written); the standstill
  // test that follows is an application of its own, not part of the emergency.
  TripScript k;
  k.depart(40);
  set(k, 600, 590);
  set(k, 600, 100);
  k.advance_to_speed(0, -1.0);
  set(k, 600, 0);
  k.advance(120.0);
  recharge_pipe(k, 600, 100, 40, 8.0);
  k.advance(200.0);
  set(k, 600, 540);
  k.advance(2.0);
  set(k, 600, 480);
  k.advance(70.0);
  set(k, 600, 540);
  k.advance(2.0);
  set(k, 600, 590);
  k.advance(10.0);
  for (auto& r : k.rows) r.eq_res_kpa.reset();
  const ControlTimeline tl = timeline(k);
  EXPECT_EQ(tl.pressure_source, "pipe");
  ASSERT_EQ(tl.applications.size(), 2u) << nlohmann::json(tl.applications).dump(1);
  EXPECT_TRUE(tl.applications[0].emergency);
  EXPECT_TRUE(tl.applications[0].released);
  EXPECT_TRUE(tl.applications[1].standstill);
  EXPECT_NEAR(tl.applications[1].reduction_kpa, 120.0, 1e-9);
  EXPECT_NEAR(tl.applications[1].held_s, 70.0, 1.0);
  ASSERT_EQ(tl.tests.size(), 1u);
  EXPECT_TRUE(tl.tests[0].departure_test);
}

TEST(Charging, EqResLastStepNotWrittenThePipeBackEndsTheTest) {
  // Standstill test 600 -> 490; on the recharge the eq-res rows stop at 570
  // (the next step is not written) while the pipe is back at 600; a second
  // test follows ten minutes later: two applications, not one.
  TripScript k;
  k.advance(30.0);
  for (int n = 0; n < 2; ++n) {
    set(k, 550, 560, "均缸压力变化");
    k.advance(1.0);
    set(k, 510, 530, "均缸压力变化");
    k.advance(1.0);
    set(k, 490, 490, "均缸压力变化");
    k.advance(65.0);
    set(k, 530, 510, "均缸压力变化");
    k.advance(1.0);
    set(k, 570, 540, "均缸压力变化");
    k.advance(5.0);
    set(k, 570, 580);
    k.advance(60.0);
    set(k, 570, 600);
    k.advance(600.0);
  }
  const ControlTimeline tl = timeline(k);
  ASSERT_EQ(tl.applications.size(), 2u) << nlohmann::json(tl.applications).dump(1);
  for (const Application& a : tl.applications) {
    EXPECT_TRUE(a.standstill);
    EXPECT_TRUE(a.released);
    EXPECT_NEAR(a.reduction_kpa, 110.0, 1e-9);
    EXPECT_NEAR(a.held_s, 65.0, 1.0);
  }
  EXPECT_TRUE(check_rules(tl).empty());
}

TEST(StandstillTests, KindsAndNoRunningBrakeViolations) {
  // Tests of 30 (too small for a running brake), 60, 170, 200 and 240 kPa
  // (beyond full service for a running brake), then an emergency test: all at
  // standstill, none a violation; each kind named.
  TripScript k;
  k.advance(30.0);
  for (double red : {30.0, 60.0, 170.0, 200.0, 240.0}) {
    k.apply(red);
    k.advance(61.0);
    k.release();
    k.advance(300.0);
  }
  set(k, 600, 590);
  set(k, 580, 10);
  k.advance(30.0);
  for (double p = 100; p <= 600; p += 100) {
    set(k, p, p - 10, "均缸压力变化");
    k.advance(1.0);
  }
  k.advance(30.0);
  const ControlTimeline tl = timeline(k);
  ASSERT_EQ(tl.tests.size(), 6u) << nlohmann::json(tl).dump(1);
  std::vector<std::string> kinds;
  for (const auto& t : tl.tests) kinds.push_back(t.kind);
  EXPECT_EQ(kinds, (std::vector<std::string>{"reduction", "minimum_reduction", "full_service",
                                             "reduction", "over_reduction", "emergency"}));
  EXPECT_FALSE(tl.tests[0].departure_test);  // 30 kPa
  EXPECT_FALSE(tl.tests[1].departure_test);  // 60 kPa
  EXPECT_TRUE(tl.tests[2].departure_test);   // 170 kPa held 61 s
  EXPECT_FALSE(tl.tests[5].departure_test);  // emergency
  EXPECT_TRUE(tl.applications[5].emergency);
  EXPECT_TRUE(check_rules(tl).empty()) << nlohmann::json(check_rules(tl)).dump(1);
  // The same reductions while moving are violations (the rules are unchanged).
  TripScript m;
  m.depart(60);
  m.apply(30);
  m.advance(40.0);
  m.release();
  m.advance(400.0);
  m.apply(200);
  m.advance(10.0);
  m.release();
  m.advance(30.0);
  std::vector<std::string> rules;
  for (const auto& v : former_rules(check_rules(timeline(m)))) rules.push_back(v.rule);
  EXPECT_EQ(rules, (std::vector<std::string>{"initial_reduction_low", "cumulative_reduction_high"}));
}

TEST(StandstillTests, HoldingReductionAfterTheStopIsNotCumulative) {
  // A running application of 120 kPa brings the train to a stop; standing,
  // the driver reduces on to 180 kPa to hold it: no cumulative_reduction_high
  // (the reduction while moving was 120). The same 180 kPa made while moving is one.
  for (const bool moving : {false, true}) {
    TripScript k;
    k.depart(30);
    k.apply(120);
    if (!moving) k.advance_to_speed(0, -0.5);
    for (double p = 460; p >= 410; p -= 20) set(k, p, p - 10, "均缸压力变化");
    k.advance(5.0);
    const auto v = check_rules(timeline(k));
    int cumulative = 0;
    for (const auto& x : v) cumulative += x.rule == "cumulative_reduction_high";
    EXPECT_EQ(cumulative, moving ? 1 : 0) << nlohmann::json(v).dump(1);
  }
}

}  // namespace
}  // namespace ltd::analysis
