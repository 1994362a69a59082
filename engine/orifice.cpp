// Orifice law of ltd-model §3 (see orifice.h).
#include "engine/orifice.h"

#include <cmath>
#include <numbers>

namespace ltd::engine {
namespace {

constexpr double kK = kAirHeatRatio;
// Critical pressure ratio (2/(k+1))^(k/(k-1)) = 0.5283 for k = 1.4.
const double kCriticalRatio = std::pow(2.0 / (kK + 1.0), kK / (kK - 1.0));
// k (2/(k+1))^((k+1)/(2(k-1))) = 0.5787 for k = 1.4.
const double kChokedFactor = kK * std::pow(2.0 / (kK + 1.0), (kK + 1.0) / (2.0 * (kK - 1.0)));
const double kSubsonicFactor = 2.0 * kK * kK / (kK - 1.0);

double forward(double p1, double p2, double area, double t) {
  const double a1 = std::sqrt(kK * kAirGasConstant * t);
  const double scale = p1 * area / a1;
  const double r = p2 / p1;
  if (r <= kCriticalRatio) return scale * kChokedFactor;
  // r^(2/k) (1 - r^((k-1)/k)) with one pow: r^((k-1)/k) = q, r^(2/k) = q^(2/(k-1)) = q^5.
  const double q = std::pow(r, (kK - 1.0) / kK);
  const double q2 = q * q;
  const double r2k = q2 * q2 * q;  // exact for k = 1.4 (2/(k-1) = 5)
  return scale * std::sqrt(kSubsonicFactor * r2k * (1.0 - q));
}

}  // namespace

double orifice_mass_flow_kg_s(double p1_pa, double p2_pa, double area_m2, double temperature_k) {
  if (!(area_m2 > 0.0) || p1_pa == p2_pa) return 0.0;
  if (p1_pa > p2_pa) return forward(p1_pa, p2_pa, area_m2, temperature_k);
  return -forward(p2_pa, p1_pa, area_m2, temperature_k);
}

double orifice_area_m2(double diameter_mm) {
  const double d = diameter_mm * 1e-3;
  return std::numbers::pi / 4.0 * d * d;
}

}  // namespace ltd::engine
