#pragma once
// The analysis projections (schema/0002_analysis.sql, docs/store.md
// "Projections"): analysis runs, per-trip results and their typed rows, the
// cohort score refreshes, and the "current" views read back.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/analysis/record_quality.h"
#include "engine/analysis/scoring.h"
#include "engine/analysis/trip_analysis.h"
#include "service/store/sqlite.h"
#include "service/store/trip_loader.h"

namespace ltd::store {

// The canonical JSON of everything the results depend on besides the events:
// engine version, every analysis option, the vehicle catalogue's content
// hash, the stored line versions, the --line / --formation overrides. The
// engine version is taken through canonical_engine_version.
// parameter_hash = sha256_hex(dump()) (nlohmann's dump sorts keys).
// The engine version in the one form the parameters carry, whoever starts the
// analysis: surrounding spaces and a leading program name ("ltdscore 0.1.0",
// as `--version` prints it) dropped, so the CLI and the API's rescore ("0.1.0")
// hash the same analysis alike (docs/store.md "Parameter hash").
std::string canonical_engine_version(const std::string& engine_version);
nlohmann::json analysis_parameters(Connection& db, const std::string& engine_version,
                                   const analysis::AnalysisOptions& options,
                                   const TripContextOptions& context);
nlohmann::json to_json(const analysis::AnalysisOptions& options);
// SHA-256 over the embedded data/vehicles and data/draft_gears files.
std::string catalogue_sha256();

// One trip analysed (or failed), ready to be written. Computed off the writer.
struct TripOutcome {
  std::int64_t trip_id = 0;
  bool ok = false;
  std::string error;  // failed: why; quarantined: kQuarantinedPrefix + the reasons
  // Non-empty: the record failed the data-quality gate (analysis::check_record_quality);
  // the trip is written as 'quarantined', not analysed, in no cohort.
  std::vector<analysis::QualityIssue> quarantine;
  std::optional<std::string> driver_id;
  std::string line_name;
  std::optional<std::int64_t> line_version;
  std::optional<std::int64_t> line_id;  // lines.id of the profile used (schema 0009)
  bool line_inferred = false;            // that profile is inferred (docs/line-infer.md)
  std::string consist_source = "none", consist_note;
  std::optional<analysis::TripAnalysis> analysis;
  std::string analysis_json;  // to_json(*analysis).dump(), "" when failed
  // Seconds spent in each stage of this trip.
  double load_s = 0, context_s = 0, analysis_s = 0, reconstruction_s = 0, serialize_s = 0;
};

// Loads trip `trip_id` from the events, passes it through the data-quality
// gate (a failing trip comes back quarantined, not analysed), resolves its
// line and train, runs analyze_trip. Every failure (no line, bad formation, analysis throws) is
// caught into ok = false with the message; only store errors propagate.
TripOutcome analyze_stored_trip(Connection& db, std::int64_t trip_id,
                                const TripContextOptions& context,
                                const analysis::AnalysisOptions& options = {});

// Writes one outcome (trip_analyses row + scene_results, key_points,
// rule_violations) and bumps the run's counters, in one transaction.
void write_trip_outcome(Connection& db, std::int64_t run_id, const TripOutcome& outcome);

// The profiles a refresh scores with: the two built-ins plus custom ones.
struct RefreshResult {
  bool refreshed = false;
  std::int64_t refresh_id = 0;
  std::int64_t scene_results = 0, scores = 0;
  std::vector<std::string> profiles;
};
// Recomputes the cohort scores of every current scene result for
// safety_first, energy_first and `custom` (none given: the custom profiles of
// the previous refresh are kept), in one transaction. Does nothing (refreshed
// = false) when there is no complete run. Throws std::invalid_argument for a
// custom profile that reuses a built-in name.
RefreshResult refresh_scores(Connection& db, const std::vector<analysis::ScoreProfile>& custom);

// True when the latest refresh predates the latest complete run (or none exists
// while a complete run does): the cohort needs a refresh.
bool scores_stale(Connection& db);

// A trip's row in current_trip_analyses.
struct CurrentAnalysis {
  std::int64_t run_id = 0;
  std::string parameter_hash, status, error;
  nlohmann::json analysis;  // null for a failed trip
};
std::optional<CurrentAnalysis> current_analysis(Connection& db, std::int64_t trip_id);

// The stored error of a quarantined trip is this prefix and its reasons joined by "; ".
inline constexpr const char* kQuarantinedPrefix = "quarantined: ";
// The reasons of a quarantined trip's error (the prefix dropped).
std::string quarantine_reasons(const std::string& error);

// The quarantined trips of the current analysis (view current_quarantined_trips),
// trip id order: reasons joined for the user, the gate's JSON with one issue
// per failed check.
struct QuarantinedTrip {
  std::int64_t trip_id = 0, run_id = 0;
  std::string reasons;           // without kQuarantinedPrefix
  nlohmann::json quality_gate;  // {"version": V, "issues": [{check, message, line}]}
};
std::vector<QuarantinedTrip> current_quarantine(Connection& db);

// UTC now as "YYYY-MM-DDTHH:MM:SS.mmmZ".
std::string utc_now();

}  // namespace ltd::store
