#pragma once
// The whole analysis of one trip (docs/analysis.md): control timeline, scenes
// on the line, key points per cycle, rule checks, conformance ω_m, the
// reconstruction of every scene passage and the per-scene indicators the
// scores are computed from (score_scenes over many trips). Pure.
#include <nlohmann/json_fwd.hpp>

#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/analysis/checks.h"
#include "engine/analysis/key_points.h"
#include "engine/analysis/reconstruction.h"
#include "engine/analysis/rules.h"
#include "engine/analysis/scenes.h"
#include "engine/analysis/scoring.h"
#include "engine/analysis/timeline.h"
#include "engine/analysis/train_class.h"
#include "engine/analysis/trip_record.h"

namespace ltd::analysis {

struct TripInput {
  std::string trip_id;
  std::string train_class;  // cohort key of the scores ("" = train_class_of(header))
  const analysis::TripHeader* header = nullptr;  // required
  std::span<const analysis::RecordRow> rows;    // record order
  const engine::LineProfile* line = nullptr;  // null: no scenes, trip-wide cycles
  std::string no_line_reason;  // why line is null (reported), e.g. "no line profile for route 5"
  std::string line_id;
  KmPostFrame frame;
  const engine::TrainSetup* train = nullptr;  // null: no reconstruction
  std::string no_train_reason;  // why train is null (reported)
  std::map<std::string, double> planned_running_time_s;  // by scene id
};

struct AnalysisOptions {
  TimelineOptions timeline;
  SceneOptions scenes;
  RuleOptions rules;
  CheckOptions checks;  // the check list's own thresholds and depot tables
  ConformanceOptions conformance;
  ReconstructionOptions reconstruction;
  TrainClassOptions train_class;
  bool reconstruct = true;
};

// Whether the trip has reconstructed forces (the reconstruction and every
// force indicator: F_cmax, W_t, coupler-force rule, ω_m's force check).
struct ForcesAvailability {
  bool available = false;
  std::string reason;  // when not available, e.g. "no line profile for route 5"
};

struct SceneResult {
  Scene scene;
  ScenePassage passage;
  std::vector<BrakeCycle> cycles;
  Conformance conformance;
  std::optional<SceneReconstruction> reconstruction;
  SceneIndicators indicators;
};

struct TripAnalysis {
  std::string trip_id;
  std::string train_class;  // cohort key of the scores (cohort_class)
  TrainClass train;         // class from the header and the thresholds it picked
  ControlTimeline timeline;
  ForcesAvailability forces;
  bool has_line = true;  // false: analysed without a line profile (no scenes)
  std::vector<SceneResult> scenes;          // passages the record enters, line order
  // Without a line profile: every running, released application of the trip
  // as a cycle (D = the next running application, else the end of the
  // record). Empty when the trip has a line (the cycles are per scene).
  std::vector<BrakeCycle> cycles;
  // The depot check list (checks.h), catalogue order; `violations` are the
  // hits of its fired judged items (violations_of).
  std::vector<CheckResult> checks;
  std::vector<RuleViolation> violations;
};

// cohort_class(classify_train(header)): "20000t" for heavy haul (gross
// rounded to 1,000 t), "ordinary_freight/2000t", ..., "unknown" without 总重.
std::string train_class_of(const analysis::TripHeader& header);

// Cycles over the whole record (no scene): what find_cycles gives for a
// passage from the first to the last row; line positions are NaN.
std::vector<BrakeCycle> find_trip_cycles(const ControlTimeline& tl,
                                         const KeyPointOptions& options = {});

TripAnalysis analyze_trip(const TripInput& input, const AnalysisOptions& options = {});

void to_json(nlohmann::json& j, const SceneResult& s);
void to_json(nlohmann::json& j, const TripAnalysis& t);

}  // namespace ltd::analysis
