#pragma once
// Rule checks over one trip (what depots check today, lkj-records.md) and the
// modular-manipulation conformance ω_m of a scene (ltd-model §8, §10, §11).
// Every rule id, limit and definition is listed in docs/analysis.md §4–§5.
#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

#include "engine/analysis/key_points.h"
#include "engine/analysis/timeline.h"

namespace ltd::analysis {

struct RuleOptions {
  // Lowest release speed while moving. The configured value is the heavy-haul
  // one; rules_for_class() sets it from the train class (train_class.h).
  double min_release_speed_kmh = 30.0;
  std::string train_class_label = "heavy haul";  // named in the release-speed message
  double moving_kmh = 0.5;              // above = moving
  double min_initial_reduction_kpa = 50.0;
  double max_cumulative_reduction_kpa_600 = 170.0;  // standard >= 550 kPa
  double max_cumulative_reduction_kpa_500 = 140.0;  // standard < 550 kPa
  double eb_full_level = 0.98;
  double coupler_force_limit_kn = 2250.0;
  double powering_after_release_s = 2.0;
  double dragging_min_speed_kmh = 5.0;
  double dragging_pipe_band_kpa = 10.0;  // pipe "at standard" = within this below
  double dragging_cylinder_kpa = 20.0;
  double dragging_duration_s = 120.0;
  double pipe_over_standard_kpa = 50.0;
  double pipe_low_kpa = 200.0;
  KeyPointOptions key_points;  // recharge time of a reduction
};

struct RuleViolation {
  std::string rule;  // stable id, docs/analysis.md §4
  double t_s = kNaN, km_post_m = kNaN;
  double value = kNaN, limit = kNaN;
  std::string unit;
  std::string message;
  int application = -1;  // index into ControlTimeline::applications, -1 = none
  std::string scene_id;  // set for scene-level checks (coupler force)
};

// The record rules are items of the check catalogue (checks.h: run_checks,
// check_rules); only the scene-level checks below live here.

// Coupler force from the reconstruction of a scene (|F| > limit): at most one.
std::vector<RuleViolation> check_coupler_force(const std::string& scene_id, double force_kn,
                                               double t_s, double km_post_m,
                                               const RuleOptions& options = {});

// Modular manipulation of experienced drivers (docs/analysis.md §5).
struct ConformanceOptions {
  double min_reduction_kpa = 50.0;      // §8: 50 kPa preferred ...
  double max_reduction_kpa = 70.0;      // ... one module = 50–70 kPa
  double min_release_speed_kmh = 38.0;  // §11: releases of experienced drivers 39–57 km/h
  double eb_full_level = 0.98;          // §8: N < N_max
  int max_eb_changes = 3;               // §8: few EB level changes per cycle
  double coupler_force_limit_kn = 2250.0;
};

struct ConformanceFailure {
  std::string check;  // "modular.release_speed", ...
  int cycle = -1;     // index into the scene's cycles, -1 = scene-wide
  double value = kNaN, limit = kNaN;
};

struct Conformance {
  int omega_m = 1;
  std::vector<ConformanceFailure> failed;
};

// max_coupler_force_kn: |F|max from the reconstruction, NaN when not reconstructed.
Conformance check_conformance(const ControlTimeline& tl, const ScenePassage& passage,
                              const std::vector<BrakeCycle>& cycles, double max_coupler_force_kn,
                              const ConformanceOptions& options = {});

void to_json(nlohmann::json& j, const RuleViolation& v);
void to_json(nlohmann::json& j, const ConformanceFailure& f);
void to_json(nlohmann::json& j, const Conformance& c);

}  // namespace ltd::analysis
