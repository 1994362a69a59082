// Finite-volume brake pipe (see brake_pipe_fluid.h and docs/engine.md,
// "Fluid brake model").
#include "engine/brake_pipe_fluid.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "engine/orifice.h"

namespace ltd::engine {
namespace {

// Density floor (kg/m³): a vented pipe reaches atmospheric pressure (1.2
// kg/m³), never this; it only keeps a numerical undershoot finite.
constexpr double kRhoFloor = 1e-3;

}  // namespace

BrakePipe::BrakePipe(std::vector<double> cell_length_m, const BrakePipeParams& params,
                     double initial_pa)
    : params_(params), dx_(std::move(cell_length_m)) {
  if (dx_.empty()) throw std::invalid_argument("BrakePipe: no cells");
  for (double d : dx_)
    if (!(d > 0.0) || !std::isfinite(d))
      throw std::invalid_argument("BrakePipe: cell lengths must be > 0");
  if (!(params_.inner_diameter_m > 0.0) || !(params_.temperature_k > 0.0) || !(initial_pa > 0.0))
    throw std::invalid_argument("BrakePipe: diameter, temperature and pressure must be > 0");
  area_ = std::numbers::pi / 4.0 * params_.inner_diameter_m * params_.inner_diameter_m;
  rt_ = kAirGasConstant * params_.temperature_k;
  c_ = std::sqrt(rt_);  // isothermal sound speed
  dx_min_ = *std::min_element(dx_.begin(), dx_.end());
  rho_.assign(dx_.size(), initial_pa / rt_);
  mom_.assign(dx_.size(), 0.0);
  flux_rho_.assign(dx_.size() + 1, 0.0);
  for (auto* v : {&face_l_rho_, &face_l_mom_, &face_r_rho_, &face_r_mom_}) v->assign(dx_.size(), 0.0);
  flux_mom_.assign(dx_.size() + 1, 0.0);
}

double BrakePipe::total_mass_kg() const {
  double m = 0.0;
  for (std::size_t j = 0; j < rho_.size(); ++j) m += rho_[j] * dx_[j];
  return m * area_;
}

void BrakePipe::add_mass(std::size_t j, double kg) {
  rho_[j] = std::max(kRhoFloor, rho_[j] + kg / (dx_[j] * area_));
}

void BrakePipe::set_pressure(std::size_t j, double pa) {
  rho_[j] = std::max(kRhoFloor, pa / rt_);
  mom_[j] = 0.0;
}

double BrakePipe::stable_step_s(double cfl) const {
  double umax = 0.0;
  for (std::size_t j = 0; j < rho_.size(); ++j) umax = std::max(umax, std::abs(mom_[j] / rho_[j]));
  return cfl * dx_min_ / (umax + c_);
}

void BrakePipe::step(double h) {
  const std::size_t n = rho_.size();
  const double c = c_, c2 = rt_;
  // HLL flux of the isothermal Euler equations between face states L and R.
  auto hll = [c, c2](double rl, double ml, double rr, double mr, double* fr, double* fm) {
    const double ul = ml / rl, ur = mr / rr;
    const double fl_r = ml, fl_m = ml * ul + rl * c2;
    const double fr_r = mr, fr_m = mr * ur + rr * c2;
    const double sl = std::min(ul, ur) - c, sr = std::max(ul, ur) + c;
    if (sl >= 0.0) {
      *fr = fl_r;
      *fm = fl_m;
    } else if (sr <= 0.0) {
      *fr = fr_r;
      *fm = fr_m;
    } else {
      const double inv = 1.0 / (sr - sl);
      *fr = (sr * fl_r - sl * fr_r + sl * sr * (rr - rl)) * inv;
      *fm = (sr * fl_m - sl * fr_m + sl * sr * (mr - ml)) * inv;
    }
  };
  auto minmod = [](double a, double b) {
    return a * b <= 0.0 ? 0.0 : (a > 0.0 ? std::min(a, b) : std::max(a, b));
  };
  // MUSCL-Hancock: minmod-limited linear reconstruction of density and
  // momentum in each cell (slopes per metre over the centre spacings, so the
  // unequal cells of a locomotive and a wagon are handled), face values
  // advanced half a step with the cell's own flux difference, HLL fluxes
  // between the evolved face values. Second order where smooth, first order
  // at fronts (no new extrema), so a pressure front keeps its shape over a
  // 4 km pipe instead of smearing a precursor ahead of the sound speed.
  for (std::size_t j = 0; j < n; ++j) {
    double sr = 0.0, sm = 0.0;
    if (j > 0 && j + 1 < n) {
      const double dl = 0.5 * (dx_[j - 1] + dx_[j]), dr = 0.5 * (dx_[j] + dx_[j + 1]);
      sr = minmod((rho_[j] - rho_[j - 1]) / dl, (rho_[j + 1] - rho_[j]) / dr);
      sm = minmod((mom_[j] - mom_[j - 1]) / dl, (mom_[j + 1] - mom_[j]) / dr);
    }
    const double half = 0.5 * dx_[j];
    double rl = std::max(kRhoFloor, rho_[j] - sr * half), ml = mom_[j] - sm * half;
    double rr = std::max(kRhoFloor, rho_[j] + sr * half), mr = mom_[j] + sm * half;
    const double k = 0.5 * h / dx_[j];
    const double d_r = k * (mr - ml);
    const double d_m = k * ((mr * mr / rr + rr * c2) - (ml * ml / rl + rl * c2));
    face_l_rho_[j] = std::max(kRhoFloor, rl - d_r);
    face_l_mom_[j] = ml - d_m;
    face_r_rho_[j] = std::max(kRhoFloor, rr - d_r);
    face_r_mom_[j] = mr - d_m;
  }
  // Closed ends (angle cocks shut at head and tail): the wall is the face
  // against a mirror state (same density, opposite velocity), which carries
  // no mass by symmetry of the HLL flux.
  hll(face_l_rho_[0], -face_l_mom_[0], face_l_rho_[0], face_l_mom_[0], &flux_rho_[0], &flux_mom_[0]);
  flux_rho_[0] = 0.0;
  for (std::size_t f = 1; f < n; ++f)
    hll(face_r_rho_[f - 1], face_r_mom_[f - 1], face_l_rho_[f], face_l_mom_[f], &flux_rho_[f],
        &flux_mom_[f]);
  hll(face_r_rho_[n - 1], face_r_mom_[n - 1], face_r_rho_[n - 1], -face_r_mom_[n - 1],
      &flux_rho_[n], &flux_mom_[n]);
  flux_rho_[n] = 0.0;
  const double d = params_.inner_diameter_m;
  const double mu = params_.dynamic_viscosity_pa_s;
  const double minor = 0.5 * params_.minor_loss_per_m;
  for (std::size_t j = 0; j < n; ++j) {
    const double k = h / dx_[j];
    rho_[j] = std::max(kRhoFloor, rho_[j] - k * (flux_rho_[j + 1] - flux_rho_[j]));
    double m = mom_[j] - k * (flux_mom_[j + 1] - flux_mom_[j]);
    if (params_.friction && m != 0.0) {
      // Implicit in the momentum: m' = m / (1 + h (f/(2D) + K/(2L)) |u|).
      const double u = std::abs(m / rho_[j]);
      const double re = rho_[j] * u * d / mu;
      const double f = re < 2000.0 ? 64.0 / std::max(re, 1e-9)
                                   : 0.3164 / std::sqrt(std::sqrt(re));  // Blasius
      // Laminar: the 64/Re term is linear in u; f u is then bounded (no 1/0).
      const double coef = (f / (2.0 * d) + minor) * u;
      m /= 1.0 + h * coef;
    }
    mom_[j] = m;
  }
}

}  // namespace ltd::engine
