// Running, grade and curve resistance (ltd-model §5; Cole 2006 §II.E–G).
#include "engine/resistance.h"

#include <cmath>
#include <stdexcept>

#include "engine/units.h"

namespace ltd::engine {
namespace {

// Röckl's curve formula, written per tonne (Cole Table/eq. 9.22 form): 6500/(R−55) N/t
// for R > 350 m, 5000/(R−30) N/t below (Röckl's small-radius branch).
constexpr double kRoecklLargeRadiusM = 350.0;

}  // namespace

double running_resistance_n(const ResistanceLaw& law, double mass_kg, double speed_ms) {
  const double v = ms_to_kmh(std::abs(speed_ms));
  const double w = law.a + law.b * v + law.c * v * v;
  if (law.law == "tbt1407" || law.law == "fitted" || law.law == "davis")
    return specific_to_force_n(w, mass_kg);  // TB/T 1407 form: w0 in N/kN of weight
  if (law.law == "handbook_n_per_t") return w * mass_kg * 1e-3;  // Cole Table 9.1: N/t
  throw std::invalid_argument("resistance: unknown running law \"" + law.law + "\"");
}

double grade_force_n(double mass_kg, double grade_permille) {
  // w_i = i N/kN (ltd-model §5): small-angle, F = −M g i/1000 (downhill i < 0 pushes forward).
  return -mass_kg * kGravity * grade_permille * 1e-3;
}

double curve_resistance_n(const ResistanceLaw& law, double mass_kg, double radius_m) {
  if (!(radius_m > 0.0)) return 0.0;
  const double r = radius_m;
  if (law.curve_law == "cn600") return specific_to_force_n(600.0 / r, mass_kg);  // TB/T: N/kN
  if (law.curve_law == "bench6116") return 6116.0 / r * mass_kg * 1e-3;  // Cole eq. 9.22: N/t
  if (law.curve_law == "roeckl") {
    const double n_per_t = r > kRoecklLargeRadiusM ? 6500.0 / (r - 55.0) : 5000.0 / (r - 30.0);
    return r > 30.0 ? n_per_t * mass_kg * 1e-3 : 0.0;
  }
  if (law.curve_law == "none") return 0.0;
  throw std::invalid_argument("resistance: unknown curve law \"" + law.curve_law + "\"");
}

VehicleResistance::VehicleResistance(const ResistanceLaw& law, double mass_kg)
    : a_(law.a), b_(law.b), c_(law.c) {
  if (law.law == "tbt1407" || law.law == "fitted" || law.law == "davis")
    weight_ = mass_kg * kGravity * 1e-3;  // N/kN of weight
  else if (law.law == "handbook_n_per_t")
    weight_ = mass_kg * 1e-3;  // N/t
  else
    throw std::invalid_argument("resistance: unknown running law \"" + law.law + "\"");
  if (law.curve_law == "cn600") {
    curve_ = Curve::PerRadius;
    curve_k_ = specific_to_force_n(600.0, mass_kg);
  } else if (law.curve_law == "bench6116") {
    curve_ = Curve::PerRadius;
    curve_k_ = 6116.0 * mass_kg * 1e-3;
  } else if (law.curve_law == "roeckl") {
    curve_ = Curve::Roeckl;
    curve_k_ = mass_kg * 1e-3;
  } else if (law.curve_law == "none") {
    curve_ = Curve::None;
  } else {
    throw std::invalid_argument("resistance: unknown curve law \"" + law.curve_law + "\"");
  }
}

double VehicleResistance::curve_n(double r) const {
  if (!(r > 0.0)) return 0.0;
  switch (curve_) {
    case Curve::PerRadius:
      return curve_k_ / r;
    case Curve::Roeckl: {
      if (!(r > 30.0)) return 0.0;
      const double n_per_t = r > kRoecklLargeRadiusM ? 6500.0 / (r - 55.0) : 5000.0 / (r - 30.0);
      return n_per_t * curve_k_;
    }
    case Curve::None:
      break;
  }
  return 0.0;
}

}  // namespace ltd::engine
