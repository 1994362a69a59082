#pragma once
// The brake pipe as a 1-D compressible gas column (ltd-model §3, "Fluid
// model"): isothermal Euler equations in conservation form,
//
//   ∂ρ/∂t + ∂(ρu)/∂x = s/A                  (s: mass fed in per unit length)
//   ∂(ρu)/∂t + ∂(ρu² + p)/∂x = −(f/(2D) + K/(2L)) ρ u |u|,     p = ρ R T,
//
// solved by a finite-volume scheme, MUSCL-Hancock (minmod-limited, second
// order where smooth) with HLL fluxes (exact mass conservation: the fluxes
// telescope, closed ends carry none), wall friction
// by the Blasius law (laminar 64/Re below Re 2,000) plus the hoses' and angle
// cocks' minor losses, integrated implicitly so that friction never limits the
// step. Explicit flux step: CFL (|u| + c) h / Δx <= cfl. Why this scheme and
// not the method of characteristics is argued in docs/engine.md.
//
// Pure, plain data, copyable (a copy is a snapshot). Pressures absolute, Pa.
#include <cstddef>
#include <vector>

namespace ltd::engine {

struct BrakePipeParams {
  double temperature_k = 288.15;     // ISA 15 °C; isothermal pipe
  double inner_diameter_m = 0.032;   // 1¼ in freight brake pipe (nominal bore 32 mm)
  bool friction = true;              // false: inviscid (the sound-speed check)
  // Minor-loss coefficient K per metre of pipe: hoses, angle cocks and the
  // coupling heads of one vehicle connection (K ≈ 1.5 per connection every
  // ~12 m: two angle cocks open ~0.2 each, hose bends and coupling ~1.1;
  // handbook values for fittings, assumption).
  double minor_loss_per_m = 1.5 / 12.0;
  double dynamic_viscosity_pa_s = 1.79e-5;  // air at 15 °C
};

class BrakePipe {
 public:
  BrakePipe() = default;
  // cell_length_m: lengths of the cells from the head (each > 0); every cell
  // starts at initial_pa.
  BrakePipe(std::vector<double> cell_length_m, const BrakePipeParams& params, double initial_pa);

  std::size_t cells() const { return rho_.size(); }
  double cell_length_m(std::size_t j) const { return dx_[j]; }
  double cell_volume_m3(std::size_t j) const { return dx_[j] * area_; }
  double pressure_pa(std::size_t j) const { return rho_[j] * rt_; }
  double velocity_ms(std::size_t j) const { return mom_[j] / rho_[j]; }
  double cell_mass_kg(std::size_t j) const { return rho_[j] * dx_[j] * area_; }
  double total_mass_kg() const;
  double sound_speed_ms() const { return c_; }
  double gas_rt() const { return rt_; }  // R T (J/kg)
  const BrakePipeParams& params() const { return params_; }

  // Mass exchange with the valves (kg; negative = taken out). The cell keeps
  // its momentum (air enters and leaves sideways). Never below a tiny floor.
  void add_mass(std::size_t j, double kg);
  void set_pressure(std::size_t j, double pa);  // tests / initial states; u = 0

  // Largest stable step (s) at this state for a CFL number `cfl` (<= 1).
  double stable_step_s(double cfl) const;
  // One flux + friction step of h seconds (h <= stable_step_s(1)).
  void step(double h);

 private:
  BrakePipeParams params_;
  std::vector<double> dx_, rho_, mom_;  // cell length, density, momentum density
  std::vector<double> flux_rho_, flux_mom_;  // at the cells' faces (cells + 1)
  std::vector<double> face_l_rho_, face_l_mom_, face_r_rho_, face_r_mom_;  // evolved face states
  double area_ = 0.0, rt_ = 0.0, c_ = 0.0, dx_min_ = 0.0;
};

}  // namespace ltd::engine
