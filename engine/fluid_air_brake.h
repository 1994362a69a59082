#pragma once
// Fluid air brake (ltd-model §3, "Fluid model"; scenario "brake":
// {"model": "fluid"}): the brake pipe as a compressible gas column
// (brake_pipe_fluid.h), fed and vented by the driver's brake valve at the
// master and at every slave locomotive (the equalising reservoir and its relay
// valve, the slaves after their LOCOTROL delay), and one 120 distributing
// valve per vehicle with its auxiliary reservoir, brake cylinder and emergency
// chamber, all joined by the orifice law (orifice.h). The brake wave, the
// gradient of the reduction along the train and the recharge come out of the
// gas dynamics and the valves, not out of assumed curves.
//
// The same commands and read-outs as EmpiricalAirBrake, so the simulator and
// the scenario runner can use either. Plain data: a copy is a snapshot.
#include <cstddef>
#include <span>
#include <vector>

#include "engine/air_brake.h"
#include "engine/brake_pipe_fluid.h"

namespace ltd::engine {

class FluidAirBrake {
 public:
  FluidAirBrake() = default;
  // vehicle_length_m[i]: length over couplers of vehicle i from the head (the
  // pipe runs through it, its valve sits at its centre); valves[i]: number of
  // 120 valves of vehicle i (0: pipe only, k > 1: a lumped vehicle of k).
  // Throws std::invalid_argument on bad input (ECP is not a pipe brake).
  FluidAirBrake(AirBrakeParams params, std::vector<double> vehicle_length_m,
                std::vector<int> valves, std::vector<BrakeSource> sources);

  void command(double t_s, const BrakeCommand& cmd);
  // Advance to t_s + dt_s. The model steps at its own step (params.fluid.step_s,
  // smaller when the CFL limit asks); a remainder shorter than one step waits
  // for the next call, so the state lags the caller by less than one step.
  void advance(double t_s, double dt_s);

  std::span<const double> cylinder_kpa() const { return cyl_kpa_; }
  std::span<const double> aux_reservoir_kpa() const { return aux_kpa_; }
  double onset_s(std::size_t i) const { return onset_s_.at(i); }
  double release_onset_s(std::size_t i) const { return release_onset_s_.at(i); }
  double pipe_kpa_at(std::size_t i) const;
  double equalising_reservoir_kpa() const;
  std::size_t size() const { return cyl_kpa_.size(); }
  const AirBrakeParams& params() const { return params_; }
  double time_s() const { return time_s_; }

  // Air bookkeeping (kg): everything inside the main reservoirs, pipe,
  // reservoirs, cylinders and chambers; what the compressors delivered; what
  // went to atmosphere. inside(now) - inside(start) = fed - vented (tests).
  double air_inside_kg() const;
  double air_fed_kg() const { return fed_kg_; }
  double air_vented_kg() const { return vented_kg_; }
  const BrakePipe& pipe() const { return pipe_; }

  // Static cylinder pressure (kPa gauge) of the 120 valve's cylinder when it
  // holds the air an auxiliary reservoir loses over a drop of q_kpa: the
  // calibrated capacity curve (docs/engine.md) and its inverse.
  double cylinder_of_aux_drop_kpa(double q_kpa) const;
  double aux_drop_of_cylinder_kpa(double p_kpa) const;

 private:
  enum Mode : unsigned char { kReleased = 0, kService = 1, kEmergency = 2 };
  struct Pending {
    double due_s;
    BrakeCommand cmd;
  };
  struct Source {  // driver's brake valve + relay valve of one locomotive
    std::size_t cell = 0;
    double delay_s = 0.0;
    double er_pa = 0.0, er_target_pa = 0.0, er_rate_pa_s = 0.0;  // gauge
    double mr_pa = 0.0;  // main reservoir, absolute
    bool emergency = false;
    std::vector<Pending> pending;
  };
  void apply(Source& s, const BrakeCommand& cmd);
  void step(double h);
  void step_sources(double h);
  void step_valves(double h);

  AirBrakeParams params_;
  BrakePipe pipe_;
  std::vector<Source> sources_;
  double applied_reduction_kpa_ = 0.0;
  bool master_emergency_ = false;
  // Per vehicle (index = vehicle).
  std::vector<std::size_t> cell_;
  std::vector<double> valves_;  // count as a factor
  std::vector<double> aux_pa_, cyl_q_pa_, ec_pa_;  // absolute; cylinder as aux-equivalent drop
  std::vector<double> ar_pa_;  // accelerated-release reservoir, absolute
  std::vector<double> cyl_kpa_, aux_kpa_;          // gauge read-outs
  std::vector<double> onset_s_, release_onset_s_;
  std::vector<unsigned char> mode_, quick_service_;
  // Capacity curve: aux drop (Pa) -> cylinder gauge (Pa), piecewise linear.
  std::vector<double> curve_q_pa_, curve_p_pa_;
  double time_s_ = 0.0;
  double fed_kg_ = 0.0, vented_kg_ = 0.0;
};

}  // namespace ltd::engine
