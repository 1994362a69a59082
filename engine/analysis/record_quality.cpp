#include "engine/analysis/record_quality.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/catalogue.h"
#include "engine/consist.h"

namespace ltd::analysis {
namespace {

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

// lo_open: v must be > lo (a mass or a length of 0 is no train), else >= lo.
void header_range(std::vector<QualityIssue>& out, const char* name, double v, double lo,
                  double hi, const char* unit, bool lo_open = false) {
  if (std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi) return;
  out.push_back({"header_range",
                 std::string(name) + " = " + num(v) + " " + unit + " is outside " +
                     (lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + "] " + unit,
                 0});
}

}  // namespace

void to_json(nlohmann::json& j, const QualityIssue& q) {
  j = {{"check", q.check}, {"message", q.message}, {"line", q.line}};
}

std::vector<QualityIssue> check_record_quality(const analysis::TripHeader& h,
                                               std::span<const analysis::RecordRow> rows,
                                               const RecordQualityLimits& lim) {
  std::vector<QualityIssue> out;
  // Header facts against the whole-train limits.
  const double max_t = engine::kMaxTrainMassKg / 1000.0;
  if (h.gross_t) header_range(out, "总重 (gross)", *h.gross_t, 0.0, max_t, "t", true);
  if (h.payload_t) header_range(out, "载重 (payload)", *h.payload_t, 0.0, max_t, "t");
  if (h.cars) header_range(out, "辆数 (cars)", *h.cars, 1, engine::kMaxTrainVehicles, "cars");
  if (h.length_units)
    header_range(out, "计长 (length)", *h.length_units, 0.0, engine::kMaxTrainLengthM / 11.0,
                 "units", true);
  if (h.pipe_standard_kpa)
    header_range(out, "定压 (pipe standard)", *h.pipe_standard_kpa, lim.min_pipe_kpa,
                 lim.max_pipe_kpa, "kPa");
  if (h.formation) {
    try {
      (void)engine::parse_formation(*h.formation, engine::Catalogue::builtin());
    } catch (const engine::FormationLimitError& e) {
      out.push_back({"formation_size", e.what(), 0});
    } catch (const engine::FormationError&) {
      // An unparsable formation is the analysis' own failure, not a quality issue.
    }
  }

  // Rows: time order and speed changes, counted, quarantined beyond the allowance.
  std::int64_t time_breaks = 0, speed_breaks = 0, speed_out = 0;
  std::int64_t first_time = 0, first_speed = 0, first_out = 0;
  double worst_back_s = 0.0, worst_rate = 0.0;
  const analysis::RecordRow* prev_speed = nullptr;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const analysis::RecordRow& r = rows[i];
    if (i > 0) {
      const double back_s = (rows[i - 1].time_ms - r.time_ms) / 1000.0;
      if (back_s > lim.time_jitter_s) {
        if (time_breaks++ == 0) first_time = r.line;
        worst_back_s = std::max(worst_back_s, back_s);
      }
    }
    if (!r.speed_kmh) continue;
    const double v = *r.speed_kmh;
    if (!std::isfinite(v) || v < 0.0 || v > lim.max_speed_kmh) {
      if (speed_out++ == 0) first_out = r.line;
      continue;
    }
    if (prev_speed && r.time_ms >= prev_speed->time_ms) {
      const double dt = std::max(1.0, (r.time_ms - prev_speed->time_ms) / 1000.0);
      const double dv = std::abs(v - *prev_speed->speed_kmh);
      if (dv > lim.speed_tolerance_kmh + lim.max_accel_kmh_per_s * dt) {
        if (speed_breaks++ == 0) first_speed = r.line;
        worst_rate = std::max(worst_rate, dv / dt);
      }
    }
    prev_speed = &r;
  }
  const double transitions = rows.size() > 1 ? static_cast<double>(rows.size() - 1) : 0.0;
  const double allowed =
      std::max<double>(lim.allowed_breaks, std::floor(lim.allowed_fraction * transitions));
  if (time_breaks > allowed)
    out.push_back({"time_order",
                   "time goes back by more than " + num(lim.time_jitter_s) + " s at " +
                       std::to_string(time_breaks) + " of " + num(transitions + 1) +
                       " rows (up to " + num(worst_back_s) + " s; first at line " +
                       std::to_string(first_time) + ")",
                   first_time});
  if (speed_breaks > allowed)
    out.push_back({"speed_change",
                   "speed changes faster than " + num(lim.max_accel_kmh_per_s) +
                       " km/h per s at " + std::to_string(speed_breaks) + " rows (up to " +
                       num(worst_rate) + " km/h per s; first at line " +
                       std::to_string(first_speed) + ")",
                   first_speed});
  if (speed_out > 0)
    out.push_back({"speed_range",
                   std::to_string(speed_out) + " speeds outside 0.." + num(lim.max_speed_kmh) +
                       " km/h (first at line " + std::to_string(first_out) + ")",
                   first_out});
  return out;
}

}  // namespace ltd::analysis
