#pragma once
// Decoupled multi-cycle optimisation of one long-downgrade scene (ltd-model §9,
// docs/optimize.md "Decoupling"): optimise the first cycle from the state at A
// with the GA, carry the recommended cycle's end state (a Simulator snapshot)
// into the next cycle, until the train leaves the downgrade.
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/optimize/cycle.h"
#include "engine/optimize/evaluator.h"
#include "engine/optimize/ga.h"
#include "engine/simulator.h"

namespace ltd::optimize {

// The train of a formation string (engine/consist.h syntax) with every slave
// group's LOCOTROL delay set to `locotrol_delay_s`. Throws engine::FormationError.
engine::TrainSetup train_setup(const std::string& formation, double locotrol_delay_s = 2.5);
// Cohort key of the scores: trailing load (wagons, loaded) rounded to 1000 t, "21000t"
// (the convention of analysis::train_class_of on the LKJ header's 总重).
std::string train_class_of(const engine::Consist& consist);

// Train state when the head reaches `scene_from_m` (point A): the train starts
// `approach_m` before A at `entry_speed_kmh` and a PI speed-holding controller
// (traction / EB, updated every second) keeps it near that speed, so the
// couplers carry the forces of steady running at A instead of the initial
// all-zero state.
engine::Simulator make_entry_state(const engine::TrainSetup& setup, const engine::LineProfile& line,
                                   const engine::SimOptions& options, double scene_from_m,
                                   double entry_speed_kmh, double approach_m);

// The GA's search step (docs/optimize.md "Step size"): Newmark dt 0.05 s
// without the predictor sweep. On the demo 4 km cycle it recommends the same
// manipulation as dt 0.02 s with the sweep (same forces at the fine step, 3
// seeds) at about half the CPU time; the recommendation is re-run at the fine
// step anyway.
engine::SimOptions default_search_options();

struct CycleRecommendation {
  int cycle = 0;
  Chromosome chromosome = 0;
  CycleOutcome outcome;                  // at the search dt
  std::optional<CycleOutcome> verified;  // the same decision at the verification dt
  GaResult ga;
  CycleEvaluator::Stats evaluation;  // simulation work of the GA's evaluations
  double wall_s = 0.0;
  const CycleOutcome& reported() const { return verified ? *verified : outcome; }
};

struct SceneRecommendation {
  std::vector<CycleRecommendation> cycles;
  int evaluations = 0;
  double wall_s = 0.0;
  bool feasible() const;          // every reported cycle meets every constraint
  double max_tensile_kn() const;  // over the reported cycles
  double max_compressive_kn() const;
  double max_force_kn() const;
};

struct SceneOptimizeOptions {
  GaOptions ga;
  int max_cycles = 10;
  // Share the simulation of common command prefixes between chromosomes
  // (CycleEvaluator; same results, fewer steps). false: each from the snapshot.
  bool share_prefixes = true;
};

// `search` is the state at A simulated with the search dt; `verify` (optional)
// the same state simulated with the fine dt: each recommended cycle is re-run
// from it, and its end state carried along a second chain.
SceneRecommendation optimize_scene(const engine::Simulator& search, const engine::Simulator* verify,
                                   const CycleContext& ctx, const SceneOptimizeOptions& options);

// A fixed manipulation repeated in every cycle until the train leaves the
// scene (the reference a recommendation is compared with).
std::vector<CycleOutcome> drive_scene(const engine::Simulator& entry, const CycleDecision& d,
                                      const CycleContext& ctx, int max_cycles = 10);
double max_force_kn(const std::vector<CycleOutcome>& cycles);

void to_json(nlohmann::json& j, const GenerationStats& s);
void to_json(nlohmann::json& j, const CycleRecommendation& c);
void to_json(nlohmann::json& j, const SceneRecommendation& r);

}  // namespace ltd::optimize
