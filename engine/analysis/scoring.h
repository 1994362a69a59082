#pragma once
// Scores (ltd-model §10 step 4, docs/analysis.md §7): min/max normalisation of
// each indicator over the trips of the same scene and train class (lower
// F_cmax, W_t and |T_r − T_plan| are better), weighted by a profile. Pure.
#include <nlohmann/json_fwd.hpp>

#include <span>
#include <string>
#include <vector>

#include "engine/analysis/timeline.h"

namespace ltd::analysis {

// One trip's indicators over one scene (what the batch stores and compares).
struct SceneIndicators {
  std::string trip_id, scene_id, train_class, driver_id;
  double f_cmax_kn = kNaN;  // max |coupler force| of the reconstruction
  double w_t_kwh = kNaN;    // traction + electric-brake work over the scene
  double t_r_s = kNaN;      // running time A -> exit
  double t_plan_s = kNaN;   // planned running time; NaN = the cohort's median T_r
  int omega_m = 0;          // modular-manipulation conformance (0/1)
  // Beyond the draft gear's capacity in this passage (the reconstruction's
  // gear_capacity): connections that went solid, and connections whose force
  // exceeded the coupler strength limit. Either makes the passage a safety
  // failure: past that point the force is the locked stiffness's, not a
  // physical one (a real train would have broken or buckled there), so it is
  // not ranked as a large F_cmax (docs/analysis.md §7).
  int gear_solid_connections = 0;
  int gear_over_limit_connections = 0;
  bool beyond_gear_capacity() const {
    return gear_solid_connections > 0 || gear_over_limit_connections > 0;
  }
};

struct ScoreProfile {
  std::string name;
  double w_f = 0.0, w_e = 0.0, w_t = 0.0, w_m = 0.0;
  static ScoreProfile safety_first();  // 0.4, 0.25, 0.25, 0.1 (§10)
  static ScoreProfile energy_first();  // 0.2, 0.5, 0.2, 0.1 (§10)
  // "safety_first" | "energy_first"; throws std::invalid_argument otherwise.
  static ScoreProfile builtin(const std::string& name);
  // {"name": "...", "w_f": .., "w_e": .., "w_t": .., "w_m": ..}; weights >= 0
  // summing to 1 (±1e-6); throws std::invalid_argument naming the problem.
  static ScoreProfile from_json(const nlohmann::json& j);
  void validate() const;  // throws std::invalid_argument
};

struct SceneScore {
  std::string trip_id, scene_id, train_class, profile;
  int cohort_size = 0;
  double n_f = kNaN, n_e = kNaN, n_t = kNaN;  // normalised 0–1 (1 = best); NaN = missing
  double part_f = 0.0, part_e = 0.0, part_t = 0.0, part_m = 0.0;  // weight × normalised
  double total = 0.0;                // sum of the parts, 0–1
  std::vector<std::string> missing;  // indicators absent for this trip (part 0)
  // Scored force-free: the passage has neither F_cmax nor W_t (not
  // reconstructed); its cohort is the force-free passages of the same scene
  // and class, and w_t, w_m are rescaled to sum to 1 (docs/analysis.md §7).
  bool force_free = false;
  // The passage went beyond the gear's capacity: its safety part is a failure
  // (n_f = 0, part_f = 0 whatever its F_cmax), and its F_cmax takes no part in
  // the min/max range of the others (one run past the limit would otherwise
  // squeeze every other passage's n_f towards 1). safety_failure says why.
  bool safety_failed = false;
  std::string safety_failure;
};

// One score per input, same order. Cohort = same scene_id and train_class,
// and the same forces availability (force-free passages apart).
std::vector<SceneScore> score_scenes(std::span<const SceneIndicators> trips,
                                     const ScoreProfile& profile);

void to_json(nlohmann::json& j, const SceneIndicators& s);
void to_json(nlohmann::json& j, const ScoreProfile& p);
void to_json(nlohmann::json& j, const SceneScore& s);

}  // namespace ltd::analysis
