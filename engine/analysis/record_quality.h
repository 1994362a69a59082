#pragma once
// The data-quality gate between the event store and the analysis (docs/analysis.md,
// "Quarantine"): a stored trip whose record no real train can have made is
// quarantined, i.e. not analysed, not scored and in no cohort, with its reasons.
// Stored events are never changed: the gate is part of the analysis parameters
// (kRecordQualityVersion), so a changed check releases trips on the next run.
// Pure: header + rows in, reasons out.
#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/analysis/trip_record.h"

namespace ltd::analysis {

// Bumped whenever a check or threshold below changes.
inline constexpr int kRecordQualityVersion = 1;

struct RecordQualityLimits {
  // Time order: a row earlier than the previous one by more than the recording
  // jitter is a break; more breaks than allowed quarantine the trip (one clock
  // correction or an unrolled midnight is allowed for).
  double time_jitter_s = 2.0;
  // Speed: |dv| above tolerance + max acceleration x max(dt, 1 s) is a change no
  // heavy-haul train makes (emergency braking is about 0.5 m/s2; 2 m/s2 = 7.2 km/h
  // per second with the 1-2 km/h recording step as tolerance).
  double speed_tolerance_kmh = 3.0;
  double max_accel_kmh_per_s = 7.2;
  double max_speed_kmh = 250.0;
  // Breaks of either kind allowed: max(min_breaks, fraction x transitions).
  int allowed_breaks = 2;
  double allowed_fraction = 0.01;
  // Header facts (when present): whole-train limits of engine/consist.h.
  double max_pipe_kpa = 1000.0, min_pipe_kpa = 300.0;
};

struct QualityIssue {
  std::string check;    // time_order | speed_change | speed_range | header_range | formation_size
  std::string message;  // for the user, with the first offending source line
  std::int64_t line = 0;  // first offending source line (0 = header)
};
void to_json(nlohmann::json& j, const QualityIssue& q);

// Empty when the trip may be analysed.
std::vector<QualityIssue> check_record_quality(const analysis::TripHeader& header,
                                               std::span<const analysis::RecordRow> rows,
                                               const RecordQualityLimits& limits = {});

}  // namespace ltd::analysis
