// The feedback advice (engine/analysis/feedback_advice.h): each threshold on
// both sides of its edge, the recommendation sentence, the on-par sentence and
// the check-list item sentences in both languages.
#include "engine/analysis/feedback_advice.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace ltd::analysis {
namespace {

// A driver on a par with the best trip on everything: no threshold crossed.
SceneStats on_par() {
  // Constructed, not assigned: GCC 12 warns (-Wrestrict, a false positive) on
  // assigning a literal to the string member once this is inlined.
  const KeyPointValues kp = {{"v_B", 70},     {"v_C", 45},    {"reduction", 50},      {"N_BC1", 0.5},
                             {"N_C1C2", 0.5}, {"N_C2D", 0.5}, {"release_to_next", 60}};
  return SceneStats{std::string("S"), std::string("21000t"), kp, kp, {}};
}

// How many of the lines contain `part`.
int count_with(const std::vector<std::string>& lines, const std::string& part) {
  int n = 0;
  for (const std::string& l : lines) n += l.find(part) != std::string::npos;
  return n;
}

const std::string kOnPar = "your key points are on a par";

TEST(FeedbackAdvice, OnParSentenceQuotesReleaseSpeedAndEbWithTheBestTrip) {
  const auto a = scene_advice(on_par());
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0],
            "On S, your key points are on a par with the best trips of the cohort: median release "
            "speed 45 km/h (best trip 45 km/h), electric braking around the release 50 % (best "
            "trip 50 %). Keep it.");
}

TEST(FeedbackAdvice, OnParWithoutBestTripOrEbLeavesThemOut) {
  SceneStats s = on_par();
  s.cohort_best.clear();
  s.driver["N_C1C2"] = NAN;
  const auto a = scene_advice(s);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0],
            "On S, your key points are on a par with the best trips of the cohort: median release "
            "speed 45 km/h. Keep it.");
}

TEST(FeedbackAdvice, NoReleaseSpeedNoSentenceAtAll) {
  SceneStats s = on_par();
  s.driver.erase("v_C");
  EXPECT_TRUE(scene_advice(s).empty());
}

TEST(FeedbackAdvice, ReleaseSpeedGapFiresAtThreeKmhNotBelow) {
  ASSERT_EQ(kReleaseSpeedGapKmh, 3.0);
  SceneStats s = on_par();
  s.cohort_best["v_C"] = 48;  // 3 km/h above the driver's 45
  auto a = scene_advice(s);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0],
            "On S, release at about 48 km/h instead of 45 km/h: a higher release speed leaves "
            "time to recharge and keeps the train stretched.");
  s.cohort_best["v_C"] = 47.99;
  a = scene_advice(s);
  EXPECT_EQ(count_with(a, "release at about"), 0);
  EXPECT_EQ(count_with(a, kOnPar), 1);
}

TEST(FeedbackAdvice, ReleaseSpeedGapNeedsTheBestTrip) {
  SceneStats s = on_par();
  s.cohort_best.erase("v_C");
  s.driver["v_C"] = 35;
  EXPECT_EQ(count_with(scene_advice(s), "release at about"), 0);
}

TEST(FeedbackAdvice, ReleaseBelowThirtyKmhFiresBelowNotAt) {
  ASSERT_EQ(kHeavyHaulMinReleaseKmh, 30.0);
  SceneStats s = on_par();
  s.driver["v_C"] = 25;
  s.cohort_best["v_C"] = 25;  // no gap to the best trip
  auto a = scene_advice(s);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0], "On S, your median release speed 25 km/h is below the 30 km/h heavy-haul "
                  "minimum.");
  s.driver["v_C"] = s.cohort_best["v_C"] = 29.99;
  EXPECT_EQ(count_with(scene_advice(s), "heavy-haul minimum"), 1);
  s.driver["v_C"] = s.cohort_best["v_C"] = 30;
  a = scene_advice(s);
  EXPECT_EQ(count_with(a, "heavy-haul minimum"), 0);
  EXPECT_EQ(count_with(a, kOnPar), 1);
}

TEST(FeedbackAdvice, ReleaseBelowThirtyNeedsNoBestTrip) {
  SceneStats s = on_par();
  s.cohort_best.clear();
  s.driver["v_C"] = 25;
  EXPECT_EQ(count_with(scene_advice(s), "heavy-haul minimum"), 1);
}

TEST(FeedbackAdvice, EbAroundReleaseFiresAtTenPointsAboveTheBestNotBelow) {
  ASSERT_EQ(kReleaseEbExcess, 0.1);
  SceneStats s = on_par();
  s.cohort_best["N_C1C2"] = 0.0;
  s.driver["N_C1C2"] = 0.1;  // exactly 10 points above
  auto a = scene_advice(s);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0], "On S, hold electric braking near 0 % around the release instead of 10 %.");
  s.driver["N_C1C2"] = 0.0999;
  a = scene_advice(s);
  EXPECT_EQ(count_with(a, "hold electric braking"), 0);
  EXPECT_EQ(count_with(a, kOnPar), 1);
  // Below the best trip's is no advice either.
  s.cohort_best["N_C1C2"] = 0.9;
  s.driver["N_C1C2"] = 0.5;
  EXPECT_EQ(count_with(scene_advice(s), "hold electric braking"), 0);
}

TEST(FeedbackAdvice, InitialReductionFiresAboveSeventyKpaNotAt) {
  ASSERT_EQ(kMaxInitialReductionKpa, 70.0);
  SceneStats s = on_par();
  s.driver["reduction"] = 70.01;
  auto a = scene_advice(s);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0], "On S, your median initial reduction is 70 kPa; 50 kPa is the preferred "
                  "reduction.");  // quoted rounded to whole kPa
  s.driver["reduction"] = 70;
  a = scene_advice(s);
  EXPECT_EQ(count_with(a, "initial reduction"), 0);
  EXPECT_EQ(count_with(a, kOnPar), 1);
}

TEST(FeedbackAdvice, ReleaseToNextFiresAtTwentySecondsShorterNotBelow) {
  ASSERT_EQ(kReleaseToNextGapS, 20.0);
  SceneStats s = on_par();
  s.cohort_best["release_to_next"] = 80;  // driver 60: 20 s shorter
  auto a = scene_advice(s);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0],
            "On S, wait longer between release and the next application (best trips: 80 s, "
            "yours: 60 s) so the auxiliary reservoirs are recharged.");
  s.cohort_best["release_to_next"] = 79.99;
  a = scene_advice(s);
  EXPECT_EQ(count_with(a, "wait longer"), 0);
  EXPECT_EQ(count_with(a, kOnPar), 1);
}

TEST(FeedbackAdvice, SeveralThresholdsGiveOneLineEachInOrder) {
  SceneStats s = on_par();
  s.driver["v_C"] = 25;            // below the best's 45 and below 30
  s.driver["N_C1C2"] = 0.9;        // 40 points above
  s.driver["reduction"] = 90;      // above 70
  s.driver["release_to_next"] = 10;  // 50 s shorter
  const auto a = scene_advice(s);
  ASSERT_EQ(a.size(), 5u);
  EXPECT_NE(a[0].find("release at about 45 km/h instead of 25 km/h"), std::string::npos);
  EXPECT_NE(a[1].find("heavy-haul minimum"), std::string::npos);
  EXPECT_NE(a[2].find("near 50 % around the release instead of 90 %"), std::string::npos);
  EXPECT_NE(a[3].find("initial reduction is 90 kPa"), std::string::npos);
  EXPECT_NE(a[4].find("best trips: 60 s, yours: 10 s"), std::string::npos);
}

TEST(FeedbackAdvice, RecommendationComesFirstAndDoesNotSuppressTheOnParSentence) {
  SceneStats s = on_par();
  s.recommended = {{"v_B", 70}, {"v_C", 45}, {"reduction", 50}, {"N_BC1", 0.5}, {"N_C1C2", 0.5}};
  const auto a = scene_advice(s);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0],
            "On S, you drive close to the optimised manipulation for 21000t trains: brake at 70 "
            "km/h, release at 45 km/h, reduce the pipe by 50 kPa; hold electric braking near 50 % "
            "during the application and near 50 % around the release.");
  EXPECT_EQ(count_with({a[1]}, kOnPar), 1);
}

TEST(FeedbackAdvice, RecommendationQuotesTheDriverAtEachDifferenceThreshold) {
  ASSERT_EQ(kRecommendSpeedDiffKmh, 2.0);
  ASSERT_EQ(kRecommendReductionDiffKpa, 10.0);
  ASSERT_EQ(kRecommendEbDiff, 0.05);
  const KeyPointValues my = {{"v_B", 70}, {"v_C", 45}, {"reduction", 50}, {"N_BC1", 0.5},
                             {"N_C1C2", 0.25}};
  // At each threshold: quoted "instead of".
  KeyPointValues rec = {{"v_B", 68}, {"v_C", 47}, {"reduction", 60}, {"N_BC1", 0.55},
                        {"N_C1C2", 0.4}};
  EXPECT_EQ(recommendation_advice("S", "21000t", rec, my),
            "On S, the optimised manipulation for 21000t trains: brake at 68 km/h instead of 70 "
            "km/h, release at 47 km/h instead of 45 km/h, reduce the pipe by 60 kPa instead of 50 "
            "kPa; hold electric braking near 55 % during the application instead of 50 % and near "
            "40 % around the release instead of 25 %.");
  // Just below each threshold: not quoted, and "close to" it.
  rec = {{"v_B", 68.01}, {"v_C", 46.99}, {"reduction", 59.99}, {"N_BC1", 0.5499},
         {"N_C1C2", 0.2501}};
  EXPECT_EQ(recommendation_advice("S", "21000t", rec, my),
            "On S, you drive close to the optimised manipulation for 21000t trains: brake at 68 "
            "km/h, release at 47 km/h, reduce the pipe by 60 kPa; hold electric braking near 55 % "
            "during the application and near 25 % around the release.");
}

TEST(FeedbackAdvice, RecommendationWithoutDriverValuesOrSomeVariables) {
  // A driver value the driver lacks is never quoted; a variable the run lacks is left out.
  const KeyPointValues rec = {{"v_C", 40}, {"N_BC1", 0.4}};
  EXPECT_EQ(recommendation_advice("S", "10000t", rec, {{"v_C", NAN}}),
            "On S, you drive close to the optimised manipulation for 10000t trains: release at 40 "
            "km/h; hold electric braking near 40 % during the application.");
}

TEST(FeedbackAdvice, TopViolationAndFiredItemSentencesInBothLanguages) {
  ItemStats i{"Low-speed release", "Do not release below 30 km/h", 7, {1, 2, 3, 4, 5, 6}, "v 12"};
  EXPECT_EQ(top_violation_advice(i, "en"),
            "Most costly rule break: Low-speed release (7 times, trips 1, 2, 3, 4, 5, …), e.g. v "
            "12. Do not release below 30 km/h.");
  i.example.reset();
  EXPECT_EQ(top_violation_advice(i, "en"),
            "Most costly rule break: Low-speed release (7 times, trips 1, 2, 3, 4, 5, …). Do not "
            "release below 30 km/h.");
  i.trips = {12, 15};
  EXPECT_EQ(fired_item_advice(i, "en"),
            "Frequent item: Low-speed release (7 times, trips 12, 15). Do not release below 30 km/h.");
  i.count = 1;
  i.trips = {12};
  EXPECT_EQ(fired_item_advice(i, "en"),
            "Frequent item: Low-speed release (1 time, trips 12). Do not release below 30 km/h.");
  const ItemStats zh{"货车低速缓解", "货车不得低于15km/h缓解", 4, {12, 15, 16, 17, 18, 19}, "x"};
  EXPECT_EQ(fired_item_advice(zh, "zh"),
            "常见项点：货车低速缓解（4次，趟次 12、15、16、17、18等）。货车不得低于15km/h缓解。");
  EXPECT_EQ(top_violation_advice(zh, "zh"),
            "扣分最多的项点：货车低速缓解（4次，趟次 12、15、16、17、18等）。货车不得低于15km/h缓解。");
}

// The Chinese scene advice: the same thresholds give the same lines (each edge
// of the English tests, in both languages), with the numbers in the sentences.
TEST(FeedbackAdvice, ChineseSceneAdviceHasTheSameLinesAtEveryEdge) {
  struct Case {
    const char* what;
    void (*set)(SceneStats&);
  };
  const Case cases[] = {
      {"on par", [](SceneStats&) {}},
      {"gap at 3 km/h", [](SceneStats& s) { s.cohort_best["v_C"] = 48; }},
      {"gap below 3", [](SceneStats& s) { s.cohort_best["v_C"] = 47.99; }},
      {"release at 29.99", [](SceneStats& s) { s.driver["v_C"] = s.cohort_best["v_C"] = 29.98; }},
      {"release at 30", [](SceneStats& s) { s.driver["v_C"] = s.cohort_best["v_C"] = 30; }},
      {"EB 10 points above", [](SceneStats& s) { s.driver["N_C1C2"] = 0.6; }},
      {"EB below 10 points", [](SceneStats& s) { s.driver["N_C1C2"] = 0.5999; }},
      {"reduction 70.01", [](SceneStats& s) { s.driver["reduction"] = 70.01; }},
      {"reduction 70", [](SceneStats& s) { s.driver["reduction"] = 70; }},
      {"release-to-next 20 s", [](SceneStats& s) { s.driver["release_to_next"] = 40; }},
      {"release-to-next 19.99 s", [](SceneStats& s) { s.driver["release_to_next"] = 40.01; }},
      {"recommended",
       [](SceneStats& s) { s.recommended = {{"v_B", 68}, {"v_C", 47}, {"N_C1C2", 0.4}}; }},
  };
  for (const Case& c : cases) {
    SceneStats s = on_par();
    c.set(s);
    const auto en = scene_advice(s, "en"), zh = scene_advice(s, "zh");
    EXPECT_EQ(en, scene_advice(s)) << c.what << ": English is the default";
    ASSERT_EQ(zh.size(), en.size()) << c.what;
    for (const std::string& l : zh) {
      EXPECT_EQ(l.rfind("在S，", 0), 0u) << c.what << ": " << l;
      EXPECT_EQ(l.find("On S"), std::string::npos) << c.what << ": " << l;
    }
  }
  SceneStats s = on_par();
  s.driver["v_C"] = 25;
  s.driver["N_C1C2"] = 0.9;
  s.driver["reduction"] = 90;
  s.driver["release_to_next"] = 10;
  const auto zh = scene_advice(s, "zh");
  ASSERT_EQ(zh.size(), 5u);
  EXPECT_EQ(zh[0], "在S，请在约 45 km/h 时缓解（您为 25 km/h）：缓解速度高一些，才有时间再充风，列车也保持拉伸。");
  EXPECT_EQ(zh[1], "在S，您的缓解速度中位数 25 km/h，低于重载货车 30 km/h 的最低缓解速度。");
  EXPECT_EQ(zh[2], "在S，缓解前后电制动请保持约 50 %（您为 90 %）。");
  EXPECT_EQ(zh[3], "在S，您的初次减压量中位数为 90 kPa，初次减压以 50 kPa 为宜。");
  EXPECT_EQ(zh[4], "在S，缓解后请等待更久再进行下一次制动（最佳趟次 60 s，您 10 s），使副风缸充满风。");
  EXPECT_EQ(scene_advice(on_par(), "zh")[0],
            "在S，您的关键操纵点与同组最佳趟次相当：缓解速度中位数 45 km/h（最佳趟次 45 km/h），"
            "缓解前后电制动 50 %（最佳趟次 50 %）。请保持。");
  const KeyPointValues my = {{"v_B", 70}, {"v_C", 45}, {"reduction", 50}, {"N_BC1", 0.5},
                             {"N_C1C2", 0.25}};
  const KeyPointValues rec = {{"v_B", 68}, {"v_C", 47}, {"reduction", 60}, {"N_BC1", 0.55},
                              {"N_C1C2", 0.4}};
  EXPECT_EQ(recommendation_advice("S", "21000t", rec, my, "zh"),
            "在S，21000t列车的优化操纵：68 km/h 时制动（您为 70 km/h），47 km/h 时缓解（您为 45 "
            "km/h），减压 60 kPa（您为 50 kPa）；电制动保持制动期间约 55 %（您为 50 %）、缓解前后约 "
            "40 %（您为 25 %）。");
  EXPECT_EQ(recommendation_advice("S", "21000t", {{"v_C", 45}}, my, "zh"),
            "在S，您的操纵已接近21000t列车的优化操纵：45 km/h 时缓解。");
}

TEST(FeedbackAdvice, NumbersAreRoundedToHundredthsThenPrinted) {
  EXPECT_EQ(advice_number(44.4), "44");
  EXPECT_EQ(advice_number(29.994, 2), "29.99");
  EXPECT_EQ(advice_number(29.996, 2), "30.00");
  EXPECT_EQ(advice_number(29.99), "30");  // a quoted speed is whole km/h
  EXPECT_EQ(advice_number(100 * 0.55), "55");
}

}  // namespace
}  // namespace ltd::analysis
