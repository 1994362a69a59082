#pragma once
// Line profiles inferred from LKJ records (docs/line-infer.md): many trips
// over the same km posts, each with its header mass and its recorded
// controls, give the grade the train felt wherever the other forces are
// known. Pure: in-memory trips (header, rows, train) in; sections with an
// equivalent grade and its standard error, line speed limits and named
// points out. No I/O.
//
// Per trip: the recorded speed at its 速度变化 rows, the km post corrected
// for the odometer drift the 过机校正 rows reveal, traction and electric
// braking from the handle level and the locomotive envelopes (rate limit,
// LOCOTROL delay), the air brake from engine::EmpiricalAirBrake driven by the
// recorded reductions, Davis running resistance. Each window between speed
// rows (its ends settled after a control change: the head speed is the
// train's mean speed only then) gives one linear equation: the mass-weighted
// mean grade under the train (every vehicle at its centre behind the head
// km post) = what the known forces leave over. All trips together (per-trip
// running-resistance and brake-efficiency scales as nuisance parameters) are
// a total-variation regularised least-squares deconvolution on a fine grid,
// cut into sections with their standard errors.
#include <nlohmann/json_fwd.hpp>

#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/simulator.h"
#include "engine/analysis/trip_record.h"

namespace ltd::analysis {

// One stored trip over the route.
struct InferTrip {
  std::string trip_id;
  const analysis::TripHeader* header = nullptr;  // required
  std::span<const analysis::RecordRow> rows;     // record order
  const engine::TrainSetup* train = nullptr;   // required (formation or equivalent consist)
};

struct LineInferOptions {
  double cell_m = 100.0;          // fine grid of the deconvolution
  double min_section_m = 200.0;   // shorter change-point segments are merged
  // Prior on the line's grade changes (total variation per km, ‰): sets the
  // weight of the total-variation fit (docs/line-infer.md). Surveyed profiles:
  // daqin-demo ~1 ‰/km, the test lines 1.5–2 ‰/km.
  double grade_change_permille_per_km = 2.0;
  // Weight of the light fit the residual scale is estimated from, per unit of
  // the median data weight of a cell.
  double tv_weight = 0.03;
  double step_s = 0.5;            // force timeline step
  double min_window_s = 60.0;     // windows between speed rows at least this long ...
  double max_window_s = 240.0;    // ... and at most this long
  double min_speed_kmh = 10.0;    // slower rows are not used (start-up, stopping)
  // Window ends (speed knots) at least L / settle_speed_m_per_s after a
  // change of the controls (handle level, brake command), L the train's
  // length: after one, the in-train motion makes the head speed the record
  // shows differ from the train's mean speed for a while that grows with the
  // train (docs/line-infer.md "In-train motion"). A window spans such knots.
  // A value <= 0 disables it.
  double settle_speed_m_per_s = 100.0;
  double locotrol_delay_s = 2.5;  // slave radio delay when the train has none
  // Noise model of one window (equivalent grade, ‰): speed quantisation and
  // in-train motion over min_window_s, plus a share of the modelled forces
  // the per-trip scales do not absorb.
  double window_sd_permille = 0.3;
  double air_brake_rel_sd = 0.08, traction_rel_sd = 0.03;
  // Priors of the per-trip nuisance scales (1 = nominal): they anchor the
  // constant-offset ambiguity between running resistance and grade.
  double resistance_scale_sd = 0.1, brake_scale_sd = 0.15;
  // Minimum data: trips with usable windows, trips over a cell for it to be
  // inside the inferred extent, and the extent's length.
  int min_trips = 2;
  int min_trips_per_cell = 2;
  double min_length_m = 3000.0;
  int min_windows_per_trip = 8;
  // Optional km-post bounds of the output (metres): the fit uses everything.
  std::optional<double> from_km_post_m, to_km_post_m;
  int threads = 1;  // trips prepared in parallel (the result does not depend on it)
  // Keep every window's equation in InferredLine::window_log (diagnostics).
  bool keep_windows = false;
};

// Not enough usable data: what() says how many trips or kilometres are missing.
class LineInferError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct InferredSection {
  double from_km_post_m = 0.0, to_km_post_m = 0.0;  // from < to
  double permille = 0.0;     // equivalent grade, + = rising as km posts increase
  double se_permille = 0.0;  // standard error
};
struct InferredLimit {
  double from_km_post_m = 0.0, to_km_post_m = 0.0, limit_kmh = 0.0;
};
struct InferredPoint {
  double km_post_m = 0.0;
  std::string name, kind;  // station | signal | neutral_section
  int trips = 0;           // trips that recorded it
};
struct TripCalibration {
  std::string trip_id;
  bool used = false;
  std::string reason;  // why not used
  int windows = 0;
  double resistance_scale = 1.0, brake_scale = 1.0;
  double rms_residual_permille = 0.0;
};

// One window's equation (LineInferOptions::keep_windows):
// y = dir·Σ share·G(km) + (ρ−1)·r + (β−1)·b, all in ‰ of grade.
struct InferredWindow {
  std::string trip_id;
  double t0_s = 0, t1_s = 0, head_km0_m = 0, head_km1_m = 0;
  double y = 0, r = 0, b = 0, drive = 0, sd = 0;
  std::vector<std::pair<double, double>> cells;  // cell centre km post (m), mass share
};

struct InferredLine {
  int direction = 1;  // +1: km posts increase in the direction of travel
  double start_km_post_m = 0.0, end_km_post_m = 0.0;
  std::vector<InferredSection> sections;  // contiguous, sorted
  std::vector<InferredLimit> limits;
  std::vector<InferredPoint> points;
  // The fine fit (cell centres, km posts) behind the sections.
  std::vector<double> cell_km_post_m, cell_permille;
  std::vector<TripCalibration> trips;
  int trips_used = 0, drivers = 0, windows = 0;
  double sigma_permille = 0.0;    // residual scale of one window
  double uncovered_m = 0.0;       // inside the extent, covered by < min_trips_per_cell trips
  double regularisation = 0.0;    // the TV weight of the fit
  std::vector<InferredWindow> window_log;  // when LineInferOptions::keep_windows
};

InferredLine infer_line(std::span<const InferTrip> trips, const LineInferOptions& options = {});

void to_json(nlohmann::json& j, const InferredSection& s);
void to_json(nlohmann::json& j, const TripCalibration& c);
void to_json(nlohmann::json& j, const InferredLine& l);

}  // namespace ltd::analysis
