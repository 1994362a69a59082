#pragma once
// Reconstruction of a scene passage with the multi-mass model (ltd-model §10
// step 3, docs/analysis.md §6): engine::Simulator driven by the recorded
// controls from the recorded state shortly before A, compared with the
// recorded speed, giving what the record cannot show: coupler force extremes
// and the traction / electric-brake energy. The running resistance is
// calibrated (a bounded scale, golden-section least squares over stretches
// without air braking) when the speed error is large.
#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

#include "engine/analysis/key_points.h"
#include "engine/analysis/scenes.h"
#include "engine/analysis/timeline.h"
#include "engine/gear_capacity.h"
#include "engine/simulator.h"

namespace ltd::analysis {

struct ReconstructionOptions {
  // Start this long before A: the start (uniform speed, centred slack, levels
  // settled) has a transient of its own, and the in-train state at A (slack
  // stretched or bunched) takes minutes to build. 30 s lost a third of a
  // tensile peak at the entry of daqin-demo's 13 km scene; on the generated
  // 200-trip fleet 60 s left the tensile peaks at p5/p95 −11/+14 % of the
  // truth (13 of 400 scenes outside 15 %), 120 s at −3/+7 % (2 of 400), for
  // ~20 % more CPU (docs/analysis.md §6). The calibration's coarse runs start
  // here too: starting them later (60 s) let the fine run drift over the first
  // minute (mean speed error 0.35 → 0.92 km/h, max 3.5 km/h).
  double lead_in_s = 120.0;
  // ... and lead_in_traction_s when traction is in force at A − lead_in_s
  // (replay_start_s). A start under traction puts the whole effort on a train
  // with centred slack at once; the run-out that follows leaves the friction
  // gears on a path the real, gradually loaded train never took, and 120 s is
  // not enough to forget it: on the generated fleet the tensile peaks of the
  // 13 km scene after a traction start (165 of its 200 passages) were +3.8 %
  // on average, sd 3.4 %, max +18 % at 120 s; at 240 s −0.1 %, sd 1.7 %, max
  // +9.5 % (all 400 scenes within 15 %), for ~10 % more CPU. Starts under
  // electric braking or idle gain little from the longer lead-in (sd 2.2 →
  // 2.1 % on the 4 km scene).
  // Values <= lead_in_s: lead_in_s always.
  double lead_in_traction_s = 240.0;
  std::string integrator = "newmark";
  // Newmark step and equilibrium tolerance of the reconstruction. The step is
  // the synthetic fleet's (50 ms; the step-size study of docs/engine.md puts
  // the peak compressive force at 50 ms within 2 % of a 1 ms reference).
  // 0 = engine::default_dt_s(integrator). The tolerance is 1 kN where the
  // truth is simulated at 100 N: on the generated 200-trip fleet 1 kN moves
  // the peaks by p5/p95 ±1.2 % (the 50 ms step's own sensitivity: 300 N moves
  // them as much) and the mean speed error by < 0.05 km/h, leaves the
  // accuracy against the truth unchanged, and saves one Newton sweep in
  // about a sixth of the steps (docs/analysis.md §6).
  double dt_s = 0.05;
  double tolerance_n = 1000.0;
  int max_iterations = 8;  // Newton iterations per step (a few steps per scene hit it)
  bool predictor_evaluation = false;  // cheaper at 50 ms (fewer sweeps per step)
  // Replay each stage of an air-brake application as the one driver command
  // that explains its recorded pressure drop (reconstruction.cpp,
  // with_inferred_brake_commands); false replays every recorded new minimum
  // as a command at its row time. Stages: drops at most brake_stage_gap_s
  // apart (as ControlOptions::stage_gap_s).
  bool infer_brake_commands = true;
  double brake_stage_gap_s = 10.0;
  // Slave radio delay when the setup has none (ltd-model §3: 2–3 s normal).
  double locotrol_delay_s = 2.5;
  // Calibration (docs/analysis.md §6), on a coarse consist of
  // `coarse_wagons_per_mass` wagons per mass, when its mean |speed error|
  // exceeds calibrate_above_kmh: first the free-running force balance on the
  // rows before the first air-brake application (free_parameter: "resistance"
  // = the running resistance scale, "mass" = the payload, "none"; resistance
  // by default: on the generated fleet the mass fit absorbed the resistance
  // error and passed it, threefold, to the tensile peaks), then one
  // brake-efficiency scale per application (sequential linearised least
  // squares over the rows from the application to the next one).
  bool calibrate = true;
  double calibrate_above_kmh = 0.5;
  int coarse_wagons_per_mass = 20;
  double coarse_dt_s = 0.1;  // step of the coarse (speed-only) runs
  std::string free_parameter = "resistance";
  double min_free_s = 40.0;        // shorter free parts are not used
  double skip_transient_s = 15.0;  // rows this soon after the start are not used
  // Wagon mass scale bounds: the header's 总重 comes from the waybill / weighbridge,
  // a few per cent at most (wider bounds let a short free part pull it far off).
  double mass_scale_min = 0.95, mass_scale_max = 1.05;
  double scale_min = 0.7, scale_max = 1.3;            // resistance scale bounds
  double brake_scale_min = 0.6, brake_scale_max = 1.4;
  double series_step_s = 1.0;  // sampling of the stored reconstruction series
  // Coupler strength limit of the gear-capacity report (tension and
  // compression): engine::GearCapacityLimits' 2,250 kN of TB/T 1335-1996
  // (ltd-model §7). A passage over it, or with a gear solid, fails safety in
  // the scores (scoring.h).
  double coupler_limit_kn = 2250.0;
};

// One air-brake application's calibrated brake-efficiency scale.
struct BrakeCalibration {
  double t_s = 0.0;  // application start (trip time); the scale holds until the next
  double scale = 1.0;
  int rows = 0;      // recorded rows the least squares used
};

// The reconstructed series at series_step_s (trip time) over [A, exit] and the
// force along the train at the scene's largest |coupler force|.
struct ReconstructionSeries {
  std::vector<double> t_s, km_post_m, speed_kmh, max_tensile_kn, max_compressive_kn;
};
struct ForceProfile {
  std::string kind;  // "tensile" | "compressive" | "" (none)
  double t_s = kNaN, km_post_m = kNaN;
  std::vector<double> coupler_force_kn;  // coupler 1 = behind the head vehicle
};

struct CouplerPeak {
  double force_kn = 0.0;  // signed, tension positive (tensile >= 0, compressive <= 0)
  int coupler = 0;        // 1-based: coupler k joins vehicles k and k+1 from the head; 0 = none
  double t_s = kNaN;      // trip time
  double km_post_m = kNaN;
};

struct SceneReconstruction {
  // Connections solid / over the coupler limit in [A, exit] (trip times; the
  // positions converted to km posts in the JSON: first_*_km_post_m).
  engine::GearCapacityReport gear_capacity;
  bool ok = false;
  std::string error;  // why not (no consist, simulator threw, ...)
  double t_start_s = kNaN, t_end_s = kNaN;  // simulated span (trip time)
  int compared_rows = 0;
  double speed_error_mean_kmh = kNaN, speed_error_max_kmh = kNaN;  // |sim − record| at rows
  double end_position_error_m = kNaN;  // sim − record head position at the end
  CouplerPeak max_tensile, max_compressive;  // over [A, exit]
  double f_cmax_kn = kNaN;                   // max(|tensile|, |compressive|)
  double traction_work_kwh = 0.0, electric_brake_work_kwh = 0.0;
  double w_t_kwh = kNaN;                     // traction + electric braking over [A, exit]
  double running_time_s = kNaN;              // T_r of the record (A -> exit)
  double sim_running_time_s = kNaN;          // head passes A -> exit in the simulation
  // Calibration.
  double resistance_scale = 1.0;
  double mass_scale = 1.0;  // wagon (payload) mass scale
  bool calibrated = false;
  double error_before_calibration_kmh = kNaN;  // coarse model, nominal scales
  double error_after_calibration_kmh = kNaN;   // coarse model, calibrated
  std::vector<BrakeCalibration> brake_calibration;
  int calibration_runs = 0;  // coarse-model runs (whole span or stretch)
  ReconstructionSeries series;
  ForceProfile worst;
  double dt_s = 0.0;
  // Solver counters of the full-consist run (connection sweeps per step is the cost).
  long long solver_steps = 0, solver_evaluations = 0, solver_not_converged = 0;
  double wall_s = 0.0;
};

// The timeline the replay is driven with when infer_brake_commands is set:
// each stage of an air-brake application (drops at most stage_gap_s apart)
// becomes one Service event of the stage's final reduction at the time its
// first recorded sample implies for a first-order fall with time constant
// tau_s (see reconstruction.cpp); applications start at their first command;
// events sorted by time. Everything else as in `tl`.
ControlTimeline with_inferred_brake_commands(const ControlTimeline& tl, double tau_s,
                                             double stage_gap_s);

// Trip time the replay of `passage` starts: options.lead_in_s before the
// entry A, or options.lead_in_traction_s when the record shows traction at
// A − lead_in_s; never before the record's first row.
double replay_start_s(const ControlTimeline& tl, const ScenePassage& passage,
                      const ReconstructionOptions& options);

// `setup` is the train the record was made with (consist from the formation
// or engine::equivalent_consist); its resistance_scale is the starting value.
SceneReconstruction reconstruct_scene(const ControlTimeline& tl, const Scene& scene,
                                      const ScenePassage& passage, const KmPostFrame& frame,
                                      const engine::TrainSetup& setup,
                                      const engine::LineProfile& line,
                                      const ReconstructionOptions& options = {});

void to_json(nlohmann::json& j, const ReconstructionOptions& o);
void to_json(nlohmann::json& j, const CouplerPeak& p);
void to_json(nlohmann::json& j, const BrakeCalibration& b);
void to_json(nlohmann::json& j, const ReconstructionSeries& s);
void to_json(nlohmann::json& j, const ForceProfile& p);
void to_json(nlohmann::json& j, const SceneReconstruction& r);

}  // namespace ltd::analysis
