#include "engine/analysis/scoring.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace ltd::analysis {
namespace {

SceneIndicators trip(std::string id, double f, double w, double tr, int m,
                     std::string scene = "S", std::string cls = "20kt") {
  SceneIndicators s;
  s.trip_id = std::move(id);
  s.scene_id = std::move(scene);
  s.train_class = std::move(cls);
  s.f_cmax_kn = f;
  s.w_t_kwh = w;
  s.t_r_s = tr;
  s.t_plan_s = 300;
  s.omega_m = m;
  return s;
}

TEST(Scoring, BuiltinProfilesSumToOne) {
  for (const auto& p : {ScoreProfile::safety_first(), ScoreProfile::energy_first()}) {
    EXPECT_NEAR(p.w_f + p.w_e + p.w_t + p.w_m, 1.0, 1e-12);
    EXPECT_NO_THROW(p.validate());
  }
  EXPECT_DOUBLE_EQ(ScoreProfile::builtin("energy_first").w_e, 0.5);
  EXPECT_THROW(ScoreProfile::builtin("nope"), std::invalid_argument);
}

TEST(Scoring, MinMaxNormalisationAndWeights) {
  const std::vector<SceneIndicators> v = {trip("a", 1000, 100, 300, 1),
                                          trip("b", 2000, 300, 330, 0),
                                          trip("c", -1500, 200, 285, 1)};
  const auto s = score_scenes(v, ScoreProfile::safety_first());
  ASSERT_EQ(s.size(), 3u);
  // F: |1000|,|2000|,|-1500| -> 1, 0, 0.5. W: 1, 0, 0.5. |T-300|: 0, 30, 15 -> 1, 0, 0.5.
  EXPECT_DOUBLE_EQ(s[0].n_f, 1.0);
  EXPECT_DOUBLE_EQ(s[1].n_f, 0.0);
  EXPECT_DOUBLE_EQ(s[2].n_f, 0.5);
  EXPECT_DOUBLE_EQ(s[2].n_e, 0.5);
  EXPECT_DOUBLE_EQ(s[2].n_t, 0.5);
  EXPECT_DOUBLE_EQ(s[0].total, 1.0);
  EXPECT_DOUBLE_EQ(s[1].total, 0.0);
  EXPECT_NEAR(s[2].total, 0.4 * 0.5 + 0.25 * 0.5 + 0.25 * 0.5 + 0.1, 1e-12);
  EXPECT_NEAR(s[2].part_f, 0.2, 1e-12);
  EXPECT_EQ(s[2].cohort_size, 3);
  const auto e = score_scenes(v, ScoreProfile::energy_first());
  EXPECT_NEAR(e[2].total, 0.2 * 0.5 + 0.5 * 0.5 + 0.2 * 0.5 + 0.1, 1e-12);
}

TEST(Scoring, CohortOfOneAndTiesAndSeparateCohorts) {
  const std::vector<SceneIndicators> v = {
      trip("a", 1000, 100, 300, 0),
      trip("b", 1200, 100, 310, 1, "S", "30kt"),  // other class: cohort of one
      trip("c", 1000, 100, 300, 1),               // tie with a
      trip("d", 900, 50, 300, 1, "T")};           // other scene: cohort of one
  const auto s = score_scenes(v, ScoreProfile::safety_first());
  EXPECT_DOUBLE_EQ(s[1].total, 1.0);
  EXPECT_EQ(s[1].cohort_size, 1);
  EXPECT_DOUBLE_EQ(s[3].total, 1.0);
  EXPECT_DOUBLE_EQ(s[0].n_f, 1.0);  // all equal -> 1
  EXPECT_DOUBLE_EQ(s[0].total, 0.9);  // ties score the same apart from ω_m
  EXPECT_DOUBLE_EQ(s[2].total, 1.0);
}

TEST(Scoring, MissingIndicatorsAndDefaultPlan) {
  auto a = trip("a", kNaN, 100, 300, 1);
  auto b = trip("b", 1000, 200, 320, 1);
  auto c = trip("c", 2000, 300, 340, 1);
  for (auto* t : {&a, &b, &c}) t->t_plan_s = kNaN;  // plan = median 320
  const auto s = score_scenes(std::vector<SceneIndicators>{a, b, c},
                              ScoreProfile::safety_first());
  ASSERT_EQ(s[0].missing.size(), 1u);
  EXPECT_EQ(s[0].missing[0], "f_cmax");
  EXPECT_DOUBLE_EQ(s[0].part_f, 0.0);
  EXPECT_DOUBLE_EQ(s[1].n_f, 1.0);
  EXPECT_DOUBLE_EQ(s[1].n_t, 1.0);  // on the median
  EXPECT_DOUBLE_EQ(s[0].n_t, 0.0);  // 20 s off, as c
  EXPECT_DOUBLE_EQ(s[2].n_t, 0.0);
}

TEST(Scoring, PassagesWithoutForcesAreScoredForceFreeInACohortOfTheirOwn) {
  // a, b reconstructed; c, d not (no consist): c and d never sit beside a and
  // b, and their total is w_t n_t + w_m ω_m rescaled by 1 / (w_t + w_m).
  const auto a = trip("a", 1000, 100, 300, 1);
  const auto b = trip("b", 2000, 300, 300, 0);
  const auto c = trip("c", kNaN, kNaN, 300, 1);
  const auto d = trip("d", kNaN, kNaN, 340, 0);
  const auto p = ScoreProfile::safety_first();  // 0.4, 0.25, 0.25, 0.1
  const auto s = score_scenes(std::vector<SceneIndicators>{a, b, c, d}, p);
  const auto alone = score_scenes(std::vector<SceneIndicators>{a, b}, p);
  for (int i : {0, 1}) {  // the reconstructed cohort is as if c and d did not exist
    EXPECT_FALSE(s[i].force_free);
    EXPECT_EQ(s[i].cohort_size, 2);
    EXPECT_DOUBLE_EQ(s[i].total, alone[i].total);
  }
  EXPECT_TRUE(s[2].force_free);
  EXPECT_EQ(s[2].cohort_size, 2);
  EXPECT_EQ(s[2].missing, (std::vector<std::string>{"f_cmax", "w_t"}));
  EXPECT_DOUBLE_EQ(s[2].total, 1.0);  // on plan, conforming: the best force-free passage
  EXPECT_DOUBLE_EQ(s[3].total, 0.0);  // 40 s off plan, not conforming
  EXPECT_DOUBLE_EQ(s[2].part_t, 0.25 / 0.35);
  EXPECT_DOUBLE_EQ(s[2].part_m, 0.1 / 0.35);
  EXPECT_EQ(nlohmann::json(s[2])["force_free"], true);
}

TEST(Scoring, PassageBeyondTheGearCapacityFailsSafetyAndLeavesTheRangeOfTheOthers) {
  // b went beyond the gear's capacity (a gear solid; then the over-limit case):
  // its safety part is a failure whatever its F_cmax, and its 18 MN do not
  // stretch the F range of a, c (which are normalised as if b were absent).
  const auto a = trip("a", 1000, 100, 300, 1);
  auto b = trip("b", -18000, 100, 300, 1);
  b.gear_solid_connections = 3;
  const auto c = trip("c", 2000, 100, 300, 1);
  const auto p = ScoreProfile::safety_first();
  const auto s = score_scenes(std::vector<SceneIndicators>{a, b, c}, p);
  const auto without_b = score_scenes(std::vector<SceneIndicators>{a, c}, p);
  EXPECT_FALSE(s[0].safety_failed);
  EXPECT_FALSE(s[2].safety_failed);
  EXPECT_DOUBLE_EQ(s[0].n_f, 1.0);
  EXPECT_DOUBLE_EQ(s[2].n_f, 0.0);
  EXPECT_DOUBLE_EQ(s[0].part_f, without_b[0].part_f);
  EXPECT_DOUBLE_EQ(s[2].part_f, without_b[1].part_f);
  EXPECT_EQ(s[1].cohort_size, 3);  // still in its cohort for energy and time
  EXPECT_TRUE(s[1].safety_failed);
  EXPECT_DOUBLE_EQ(s[1].n_f, 0.0);
  EXPECT_DOUBLE_EQ(s[1].part_f, 0.0);
  EXPECT_DOUBLE_EQ(s[1].total, 0.25 + 0.25 + 0.1);
  EXPECT_NE(s[1].safety_failure.find("3 connection(s) solid"), std::string::npos);
  const nlohmann::json j = s[1];
  EXPECT_TRUE(j["safety_failed"].get<bool>());
  EXPECT_TRUE(j.contains("safety_failure"));
  EXPECT_FALSE(nlohmann::json(s[0])["safety_failed"].get<bool>());
  EXPECT_FALSE(nlohmann::json(s[0]).contains("safety_failure"));
  EXPECT_TRUE(nlohmann::json(b)["beyond_gear_capacity"].get<bool>());

  // Over the coupler limit alone (no gear solid) fails the same way, even when
  // its force is the smallest of the cohort (a limit lower than the forces).
  auto d = trip("d", 500, 100, 300, 1);
  d.gear_over_limit_connections = 1;
  const auto t = score_scenes(std::vector<SceneIndicators>{a, c, d}, p);
  EXPECT_TRUE(t[2].safety_failed);
  EXPECT_DOUBLE_EQ(t[2].n_f, 0.0);
  EXPECT_DOUBLE_EQ(t[0].n_f, 1.0);
  EXPECT_FALSE(t[0].safety_failed);
}

TEST(Scoring, CustomProfileFromJson) {
  const auto p = ScoreProfile::from_json(
      nlohmann::json{{"name", "depot"}, {"w_f", 0.5}, {"w_e", 0.2}, {"w_t", 0.2}, {"w_m", 0.1}});
  EXPECT_EQ(p.name, "depot");
  EXPECT_DOUBLE_EQ(p.w_f, 0.5);
  EXPECT_THROW(ScoreProfile::from_json(
                   nlohmann::json{{"w_f", 0.5}, {"w_e", 0.5}, {"w_t", 0.2}, {"w_m", 0.1}}),
               std::invalid_argument);
  EXPECT_THROW(ScoreProfile::from_json(nlohmann::json{{"w_f", 1.0}}), std::invalid_argument);
  EXPECT_THROW(ScoreProfile::from_json(
                   nlohmann::json{{"w_f", -0.1}, {"w_e", 0.6}, {"w_t", 0.4}, {"w_m", 0.1}}),
               std::invalid_argument);
  const auto j = nlohmann::json(score_scenes(std::vector<SceneIndicators>{trip("a", 1, 1, 1, 1)},
                                             p)[0]);
  EXPECT_DOUBLE_EQ(j["total"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["parts"]["f"].get<double>(), 0.5);
}

}  // namespace
}  // namespace ltd::analysis
