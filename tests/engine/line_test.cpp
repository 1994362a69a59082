#include "engine/line.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>

namespace ltd::engine {
namespace {

LineProfile sample() {
  return LineProfile::from_json(nlohmann::json::parse(R"({
    "grades": [{"from_m": 1000, "to_m": 5000, "permille": -10.5},
               {"from_m": 0, "to_m": 1000, "permille": 2.0},
               {"from_m": 6000, "to_m": 7000, "permille": 4.0}],
    "curves": [{"from_m": 2000, "to_m": 2500, "radius_m": 800}],
    "limits": [{"from_m": 0, "to_m": 7000, "limit_kmh": 80}]})"));
}

TEST(Line, LookupsSortedAndHalfOpen) {
  LineProfile l = sample();
  EXPECT_DOUBLE_EQ(l.grade_permille(500), 2.0);
  EXPECT_DOUBLE_EQ(l.grade_permille(1000), -10.5);  // [from, to)
  EXPECT_DOUBLE_EQ(l.grade_permille(5500), 0.0);    // gap
  EXPECT_DOUBLE_EQ(l.grade_permille(-10), 0.0);
  EXPECT_DOUBLE_EQ(l.curve_radius_m(2100), 800.0);
  EXPECT_DOUBLE_EQ(l.curve_radius_m(2600), 0.0);
  EXPECT_DOUBLE_EQ(l.limit_kmh(100), 80.0);
  EXPECT_TRUE(std::isinf(l.limit_kmh(8000)));
}

TEST(Line, HintGivesTheSameAnswersSequentially) {
  LineProfile l = sample();
  std::size_t hint = 0;
  for (double x = -100; x < 8000; x += 7.3)
    ASSERT_DOUBLE_EQ(l.grade_permille(x, &hint), l.grade_permille(x)) << x;
  for (double x = 8000; x > -100; x -= 11.1)  // and backwards
    ASSERT_DOUBLE_EQ(l.grade_permille(x, &hint), l.grade_permille(x)) << x;
}

// Curves have gaps (straight track) between sections: the hint must give the
// same answers there too, walking and jumping (the gap shortcut keeps the hint).
TEST(Line, HintGivesTheSameAnswersInGapsAndJumps) {
  const LineProfile l({{0, 9000, 1.0}},
                      {{500, 900, 600}, {1500, 1600, 800}, {1600, 2400, 1200}, {5000, 6000, 900}});
  std::size_t hint = 0;
  for (double x = -100; x < 8000; x += 3.7)
    ASSERT_DOUBLE_EQ(l.curve_radius_m(x, &hint), l.curve_radius_m(x)) << x;
  for (double x = 8000; x > -100; x -= 5.9)
    ASSERT_DOUBLE_EQ(l.curve_radius_m(x, &hint), l.curve_radius_m(x)) << x;
  std::uint64_t r = 12345;
  for (int k = 0; k < 2000; ++k) {
    r = r * 6364136223846793005ULL + 1442695040888963407ULL;
    const double x = -200.0 + static_cast<double>(r >> 11) * 0x1.0p-53 * 8400.0;
    ASSERT_DOUBLE_EQ(l.curve_radius_m(x, &hint), l.curve_radius_m(x)) << x;
  }
  for (double x : {500.0, 900.0, 1500.0, 1600.0, 2400.0, 4999.999, 6000.0}) {
    ASSERT_DOUBLE_EQ(l.curve_radius_m(x, &hint), l.curve_radius_m(x)) << x;
  }
}

// A piece is the section holding the position or the gap around it (value 0,
// infinite ends before the first / after the last section): every position
// inside it has the piece's value, and its ends are where the value may change.
TEST(Line, PiecesAreSectionsAndTheGapsBetween) {
  const LineProfile l({{0, 9000, 1.0}},
                      {{500, 900, 600}, {1500, 1600, 800}, {1600, 2400, 1200}, {5000, 6000, 900}});
  const double inf = std::numeric_limits<double>::infinity();
  auto expect_piece = [&](double x, double from, double to, double value) {
    std::size_t hint = 0;
    const LinePiece p = l.curve_piece(x, &hint);
    EXPECT_EQ(p.from_m, from) << x;
    EXPECT_EQ(p.to_m, to) << x;
    EXPECT_EQ(p.value, value) << x;
  };
  expect_piece(-50.0, -inf, 500.0, 0.0);
  expect_piece(500.0, 500.0, 900.0, 600.0);
  expect_piece(900.0, 900.0, 1500.0, 0.0);
  expect_piece(1599.0, 1500.0, 1600.0, 800.0);
  expect_piece(1600.0, 1600.0, 2400.0, 1200.0);
  expect_piece(3000.0, 2400.0, 5000.0, 0.0);
  expect_piece(7000.0, 6000.0, inf, 0.0);
  EXPECT_EQ(LineProfile().grade_piece(10.0).from_m, -inf);
  EXPECT_EQ(LineProfile().grade_piece(10.0).to_m, inf);
  // Walking with a hint, and jumping: the piece always holds x, with the lookup's value.
  std::size_t hint = 0;
  std::uint64_t r = 99;
  for (int k = 0; k < 4000; ++k) {
    double x;
    if (k < 2000) {
      x = -100.0 + 3.7 * k;
    } else {
      r = r * 6364136223846793005ULL + 1442695040888963407ULL;
      x = -200.0 + static_cast<double>(r >> 11) * 0x1.0p-53 * 8400.0;
    }
    const LinePiece p = l.curve_piece(x, &hint);
    ASSERT_TRUE(p.from_m <= x && x < p.to_m) << x;
    ASSERT_EQ(p.value, l.curve_radius_m(x)) << x;
    ASSERT_EQ(l.grade_piece(x).value, l.grade_permille(x)) << x;
  }
}

TEST(Line, HeightIsTheIntegralOfGrade) {
  LineProfile l = sample();
  // Analytic: +2 m over the first km, then −10.5 ‰ x 4 km = −42 m, flat gap, +4 m.
  EXPECT_NEAR(l.height_m(0), 0.0, 1e-12);
  EXPECT_NEAR(l.height_m(1000), 2.0, 1e-12);
  EXPECT_NEAR(l.height_m(3000), 2.0 - 21.0, 1e-12);
  EXPECT_NEAR(l.height_m(5500), -40.0, 1e-12);
  EXPECT_NEAR(l.height_m(7000), -36.0, 1e-12);
  EXPECT_NEAR(l.height_m(9000), -36.0, 1e-12);
}

TEST(Line, RejectsOverlapsAndBadSections) {
  EXPECT_THROW(LineProfile({{0, 100, 1}, {50, 200, 2}}, {}), std::invalid_argument);
  EXPECT_THROW(LineProfile({{100, 100, 1}}, {}), std::invalid_argument);
  EXPECT_THROW(LineProfile({}, {{0, 100, -5}}), std::invalid_argument);
  EXPECT_THROW(LineProfile::from_json(nlohmann::json::parse(R"({"grades":[{"from_m":0}]})")),
               std::invalid_argument);
}

}  // namespace
}  // namespace ltd::engine
