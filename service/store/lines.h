#pragma once
// Line profiles: the JSON format of docs/line-format.md (km posts, either
// km-post direction), its strict validation, its append-only versions in the
// store (tables lines, line_routes) and the conversion into the engine's
// travel-direction form (ltd::engine::LineProfile).
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "engine/line.h"
#include "service/store/sqlite.h"

namespace ltd::store {

enum class KmDirection { kIncreasing, kDecreasing };  // km posts along the direction of travel

struct LineGrade {
  double from_km = 0, to_km = 0, permille = 0;
  // Standard error of `permille` (extension "permille_se", docs/line-format.md):
  // set on inferred profiles (docs/line-infer.md), absent on surveyed ones.
  std::optional<double> permille_se = std::nullopt;
};  // + = rising with km posts
struct LineCurve {
  double from_km = 0, to_km = 0, radius_m = 0;
};
struct LineLimit {
  double from_km = 0, to_km = 0, limit_kmh = 0;
};
struct LinePoint {
  double km = 0;
  std::string name, kind;  // kind: station | signal | neutral_section | other
};

// How an inferred profile was made (extension "inferred", docs/line-format.md).
struct LineInference {
  std::string method;  // "ltd-line-infer/1"
  int trips = 0;       // trips the grades rest on
  int drivers = 0;
};

// A validated profile in km posts; sections sorted by from_km, points by km.
struct LineDef {
  std::string name;
  std::vector<std::string> routes;  // LKJ route numbers (交路号) this line serves
  KmDirection direction = KmDirection::kIncreasing;
  std::optional<double> origin_km;  // position 0 of travel; default: start of the grades
  std::vector<LineGrade> grades;    // contiguous, non-empty: they define the line's extent
  std::vector<LineCurve> curves;    // non-overlapping, gaps = straight track
  std::vector<LineLimit> limits;    // non-overlapping, gaps = no line limit
  std::vector<LinePoint> points;
  std::optional<LineInference> inferred;  // set: the grades are inferred from records

  double start_km() const { return grades.front().from_km; }
  double end_km() const { return grades.back().to_km; }
};

// A profile that breaks a rule. what() = "<source>: <field>: <reason>",
// field like "grades[3].to_km" (index into the input array).
class LineFormatError : public std::runtime_error {
 public:
  LineFormatError(const std::string& source, std::string field, const std::string& reason)
      : std::runtime_error(source + ": " + field + ": " + reason), field(std::move(field)) {}
  std::string field;
};

// Parses and validates a profile; `source` names it in messages.
LineDef parse_line_json(std::string_view text, const std::string& source);
// Canonical JSON text (stable key order, sorted sections): what is stored and hashed.
std::string canonical_line_json(const LineDef& def);

struct StoredLine {
  std::int64_t id = 0;
  std::int64_t version = 0;
  std::string sha256, imported_at;
  LineDef def;
};
struct LineImport {
  std::int64_t id = 0, version = 0;
  bool duplicate = false;  // same canonical content as the latest version of that name
  std::string sha256;
};

// Appends `def` as the next version of def.name unless it equals the latest.
LineImport import_line(Connection& db, const LineDef& def);
std::optional<StoredLine> latest_line(Connection& db, const std::string& name);
// Latest version of the most recently imported line that lists `route`.
std::optional<StoredLine> latest_line_for_route(Connection& db, const std::string& route);
// Latest version of every line, by name.
std::vector<StoredLine> list_lines(Connection& db);

// The profile in travel coordinates: pos_m = metres from origin_km in the
// direction of travel, grades signed in that direction (negative = downhill).
struct TravelPoint {
  double pos_m = 0;
  std::string name, kind;
};
struct TravelProfile {
  double origin_km = 0;
  KmDirection direction = KmDirection::kIncreasing;
  std::vector<engine::GradeSection> grades;  // sorted by from_m
  std::vector<engine::CurveSection> curves;
  std::vector<engine::LimitSection> limits;
  std::vector<TravelPoint> points;
  double pos_m(double km) const;  // km post -> travel position
};
TravelProfile to_travel(const LineDef& def);
// The engine's LineProfile of `t` (defined in line_engine.cpp; needs engine/line.cpp).
engine::LineProfile to_engine_profile(const TravelProfile& t);

}  // namespace ltd::store
