#include "engine/fast_exp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>

namespace ltd::engine {
namespace {

// Distance in units in the last place between two positive finite doubles.
double ulps(double a, double b) {
  return std::abs(a - b) / (std::nextafter(b, std::numeric_limits<double>::infinity()) - b);
}

// Within 3 ulp of libm over the whole fast range, with the ranges the
// connection sweep uses (gear strokes 0 … 0.2 m, −h4·|dv| down to −40,
// −|dy|/h5 down to −700) sampled densely; exact at 0.
TEST(FastExp, MatchesLibmWithinThreeUlp) {
  std::uint64_t s = 0x9e3779b97f4a7c15ULL;
  auto uniform = [&](double lo, double hi) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  double worst = 0.0;
  for (auto [lo, hi] : {std::pair{-700.0, 700.0}, std::pair{-40.0, 0.5}, std::pair{0.0, 0.2},
                        std::pair{-1e-3, 1e-3}}) {
    for (int k = 0; k < 200000; ++k) {
      const double x = uniform(lo, hi);
      const double d = ulps(fast_exp(x), std::exp(x));
      worst = std::max(worst, d);
      ASSERT_LE(d, 3.0) << "x = " << x;
    }
  }
  for (int j = -22400; j <= 22400; ++j) {  // every reduction boundary region: x = j ln2/32
    const double x = j * 0.6931471805599453 / 32.0;
    ASSERT_LE(ulps(fast_exp(x), std::exp(x)), 3.0) << "x = " << x;
  }
  EXPECT_EQ(fast_exp(0.0), 1.0);
  RecordProperty("worst_ulp", std::to_string(worst));
}

TEST(FastExp, OutsideTheFastRangeIsLibm) {
  EXPECT_EQ(fast_exp(-800.0), std::exp(-800.0));
  EXPECT_EQ(fast_exp(705.0), std::exp(705.0));
  EXPECT_EQ(fast_exp(-std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_TRUE(std::isinf(fast_exp(std::numeric_limits<double>::infinity())));
  EXPECT_TRUE(std::isnan(fast_exp(std::numeric_limits<double>::quiet_NaN())));
}

}  // namespace
}  // namespace ltd::engine
