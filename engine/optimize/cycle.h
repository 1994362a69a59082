#pragma once
// One brake-release cycle on a long downgrade (ltd-model §8, §9;
// docs/optimize.md): the decision variables and their gene ranges, the driving
// policy that turns a decision into master commands, the constraints of good
// practice as penalties, and the objective
//
//   J = α1 |T_run − T_goal| + α2 |F_tensile,max| + α3 |F_compressive,max| + penalties
//
// (times in s, forces in kN). A cycle is simulated from a Simulator snapshot;
// the snapshot is never modified, so one snapshot serves every individual.
#include <algorithm>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "engine/line.h"
#include "engine/optimize/ga.h"
#include "engine/simulator.h"

namespace ltd::optimize {

// A gene value g in 0..15 maps linearly onto [lo, hi]: lo + (hi − lo)·g/15.
struct GeneRange {
  double lo = 0.0, hi = 0.0;
  double at(int g) const { return lo + (hi - lo) * g / (kGeneLevels - 1); }
  int nearest(double x) const;  // the gene whose value is closest to x
};

// Gene order in the chromosome: 0 = v_B, 1 = v_C, 2 = N_BC, 3 = N_C'C''.
struct GeneRanges {
  GeneRange v_b_kmh{60.0, 75.0};
  GeneRange v_c_kmh{30.0, 45.0};  // published search range [30, 40], extended to 45
  GeneRange n_bc{0.3, 0.9};       // EB level during the application (B to C')
  GeneRange n_cc{0.3, 0.9};       // EB level around the release (C' to C'')
  // v_B's upper end is min(v_b_kmh.hi, lowest limit over the scene − margin).
  double limit_margin_kmh = 2.0;
};

struct CycleDecision {
  double v_b_kmh = 0.0, v_c_kmh = 0.0, n_bc = 0.0, n_cc = 0.0;
};

// The driver's fixed rules around the decision variables.
struct CyclePolicy {
  double reduction_kpa = 50.0;     // P_BC: the preferred 50 kPa (§8)
  double hold_eb_level = 0.8;      // EB before B and after C'' (N_C''D)
  double cprime_lead_kmh = 3.0;    // C': EB switches to N_C'C'' at v_C + this on the way down
  double cdprime_after_s = 30.0;   // C'' = C + this (release wave and exhaust)
  double release_window_s = 40.0;  // a cycle lasts at least this long after C
  double control_period_s = 0.1;   // speed / position checked at this period
  double max_brake_s = 600.0;      // B to C guard: release forced, constraint violated
  double max_cycle_s = 1800.0;     // whole-cycle guard
};

struct ObjectiveWeights {
  double alpha1 = 10.0;  // per s of |T_run − T_goal|
  double alpha2 = 1.0;   // per kN of the maximum tensile coupler force
  double alpha3 = 1.0;   // per kN of the maximum compressive coupler force
  // T_goal of a cycle covering d metres = t_goal_s · d / t_goal_length_m
  // (published: 300 s for a 4 km section).
  double t_goal_s = 300.0;
  double t_goal_length_m = 4000.0;
};

struct Constraints {
  double min_release_kmh = 30.0;  // release above the heavy-haul minimum
  double min_reduction_kpa = 50.0, max_reduction_kpa = 170.0;
  double eb_full_level = 0.98;       // N < N_max
  double coupler_limit_kn = 2250.0;  // TB/T 1335-1996, tension and compression
  // Reduction (kPa) -> recharge time (s); empty = EmpiricalAirBrake::recharge_time_s.
  std::function<double(double)> recharge_time_s;
  double penalty_base = 1e4;      // added once per violated constraint
  double penalty_per_unit = 100;  // per kN, s or km/h of violation
};

struct CycleContext {
  const engine::LineProfile* line = nullptr;  // for the speed limits
  double scene_from_m = 0.0, scene_to_m = 0.0;
  GeneRanges ranges;
  CyclePolicy policy;
  ObjectiveWeights objective;
  Constraints constraints;

  double lowest_limit_kmh() const;  // over [scene_from_m, scene_to_m], +inf when none
  double v_b_hi_kmh() const;        // v_B's effective upper bound
  CycleDecision decode(Chromosome c) const;
  Chromosome encode(const CycleDecision& d) const;  // nearest genes
};

struct Violation {
  std::string constraint;  // reduction | eb_full | release_speed | release_not_reached |
                           // recharge | coupler_force | speed_limit | cycle_time
  double value = 0.0, limit = 0.0;
};

struct CycleOutcome {
  CycleDecision decision;
  bool applied = false;       // B happened
  bool released = false;      // C happened
  bool ends_at_exit = false;  // true: the head left the scene; false: next application D
  // Key points (time s, head position m on the line, head speed km/h); NaN when absent.
  double t_start_s = 0, t_b_s = 0, t_cprime_s = 0, t_c_s = 0, t_cdprime_s = 0, t_end_s = 0;
  double pos_start_m = 0, pos_b_m = 0, pos_c_m = 0, pos_end_m = 0;
  double speed_start_kmh = 0, speed_b_kmh = 0, speed_c_kmh = 0, speed_end_kmh = 0;
  double min_speed_kmh = 0, max_speed_kmh = 0;
  double release_time_s = 0;     // C -> D, NaN when the cycle ends at the exit
  double recharge_needed_s = 0;  // recharge time of the reduction
  // Extremes over every connection and step of the cycle.
  double max_tensile_kn = 0, max_compressive_kn = 0;  // both >= 0 (compression as magnitude)
  int max_tensile_coupler = -1, max_compressive_coupler = -1;  // 0-based connection index
  double max_tensile_t_s = 0, max_compressive_t_s = 0;
  double t_run_s = 0, t_goal_s = 0, distance_m = 0;
  double objective = 0, penalty = 0, j = 0;  // j = objective + penalty
  std::vector<Violation> violations;
  bool feasible() const { return violations.empty(); }
  double max_force_kn() const { return std::max(max_tensile_kn, max_compressive_kn); }
};

// Drives one cycle from `start` (copied) with decision `d` under ctx.policy:
// EB at the hold level until the head speed reaches v_B (at once if already
// above); B: service application of policy.reduction_kpa and EB N_BC; C': EB
// N_C'C'' at v_C + lead; C: release at v_C; C'': EB back to the hold level;
// end at D (speed back at v_B inside the scene) or when the head leaves the
// scene (not before C + release_window_s). `end`, when given, receives the
// final state (the next cycle's start).
CycleOutcome simulate_cycle(const engine::Simulator& start, const CycleDecision& d,
                            const CycleContext& ctx, engine::Simulator* end = nullptr);

// The resumable state of one cycle simulation: simulate_cycle is
// `CycleRun r(start, ctx); r.advance(d); return r.finish(d);`. A CycleRun is
// copyable (a snapshot of the policy's state machine and the train), so runs
// that share a prefix of master commands can share its simulation
// (CycleEvaluator): advance() can stop at the first control check, before any
// of its bookkeeping, at which a decision with another v_B or v_C would act
// differently; resuming from that copy with that decision gives bit-identical
// results to driving it from the start.
class CycleRun {
 public:
  enum class Phase { kHold, kBraking, kReleased, kDone };
  // Where advance() stops early (kNever: it runs the cycle to its end).
  //  kBrakeAt:   in the hold phase, at the first check with head speed >= v_kmh
  //              (the check at which a decision with v_B = v_kmh applies B);
  //  kCprimeAt:  in the braking phase, at the first check at which a decision
  //              with v_C = v_kmh reaches C' or C (speed <= v_C + lead or <= v_C,
  //              or the max_brake_s guard);
  //  kNextAt:    after the release, at the first check with the head inside the
  //              scene and head speed >= v_kmh (where v_B = v_kmh ends the cycle at D).
  struct Stop {
    enum class Kind { kNever, kBrakeAt, kCprimeAt, kNextAt } kind = Kind::kNever;
    double v_kmh = 0.0;
  };

  CycleRun(const engine::Simulator& start, const CycleContext& ctx);  // EB to the hold level
  // Drives with decision `d` until `stop` or the end of the cycle; true when
  // stopped by `stop` (the run can be resumed, with another decision that
  // agrees with `d` on everything used so far), false when the cycle is over.
  bool advance(const CycleDecision& d, const Stop& stop);
  bool advance(const CycleDecision& d);  // to the end of the cycle
  Phase phase() const { return phase_; }
  long steps() const { return steps_; }  // steps integrated by this run and its ancestors
  // Outcome of a finished run (constraints and objective for decision `d`);
  // `end`, when given, receives the final state.
  CycleOutcome finish(const CycleDecision& d, engine::Simulator* end = nullptr) const;

 private:
  const CycleContext* ctx_;
  engine::Simulator sim_;
  CycleOutcome o_;
  Phase phase_ = Phase::kHold;
  long n_ = 0, check_every_ = 1, steps_ = 0;
  double half_head_ = 0.0, half_tail_ = 0.0;
  double max_overspeed_ = 0.0, overspeed_limit_;
  double max_t_ = 0.0, max_c_ = 0.0;
  bool cprime_ = false, cdprime_ = false, forced_release_ = false, timed_out_ = false;
};

// Head (front of vehicle 0) line position of a simulator.
double head_position_m(const engine::Simulator& sim);

void to_json(nlohmann::json& j, const CycleDecision& d);
void to_json(nlohmann::json& j, const Violation& v);
void to_json(nlohmann::json& j, const CycleOutcome& o);

}  // namespace ltd::optimize
