#pragma once
// Replaying one stored trip from its events (trips + records rows) into the
// in-memory form the analysis takes (analysis::TripHeader + RecordRows), and
// resolving the line profile and the train it ran with.
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/line.h"
#include "engine/simulator.h"
#include "engine/analysis/trip_record.h"
#include "service/store/lines.h"
#include "service/store/sqlite.h"

namespace ltd::store {

// A trip id that is not in the store, or a trip that cannot be resolved
// (no line for its route, ...). what() is meant for the user.
class TripLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct StoredTrip {
  std::int64_t id = 0;
  analysis::TripHeader header;
  std::vector<analysis::RecordRow> rows;  // file order (records.seq)
};

// Header and rows of trip `trip_id` exactly as stored. Throws TripLoadError
// when the trip does not exist.
StoredTrip load_trip(Connection& db, std::int64_t trip_id);

// How to pick the line and the train of a trip.
struct TripContextOptions {
  std::string line_name;  // "" = the line whose routes list the trip's route
  std::string formation;  // "" = the trip's stored formation, else the equivalent consist
};

// A trip made ready for analysis: the line in the engine's frame and the train.
struct TripContext {
  // Unset when no stored line profile covers the trip's route (or the trip
  // has no route): the trip is then analysed without one, no_line_reason says why.
  std::optional<StoredLine> line;
  std::string no_line_reason;  // e.g. "no line profile for route 5"
  std::unique_ptr<engine::LineProfile> profile;
  double origin_km_post_m = 0.0;
  int direction = 1;  // KmPostFrame::direction
  // The train, or null when neither a formation nor the header facts give one
  // (the analysis then has no reconstruction); consist_note says why.
  std::unique_ptr<engine::TrainSetup> train;
  std::string consist_source = "none";  // formation | equivalent | none
  std::string consist_note;
};

// Resolves the line and the consist of `trip`. No line for the trip's route
// (or no route) is no error: line stays unset with no_line_reason. A --line
// NAME that is not stored, or a formation that does not parse, throws
// TripLoadError; missing header facts give train = null.
TripContext resolve_trip_context(Connection& db, const StoredTrip& trip,
                                 const TripContextOptions& options);

}  // namespace ltd::store
