#pragma once
// A line profile along the direction of travel: positions in metres growing in
// the direction of travel, grades in ‰ (negative = downhill in that direction),
// curves by radius, speed limits. The service converts stored km-post profiles
// (either km-post direction) into this form.
#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

namespace ltd::engine {

struct GradeSection { double from_m, to_m, permille; };
struct CurveSection { double from_m, to_m, radius_m; };
struct LimitSection { double from_m, to_m, limit_kmh; };
// A stretch [from_m, to_m) over which a lookup returns one value: a section, or
// the gap between two (value 0; ±inf ends before the first / after the last).
struct LinePiece { double from_m, to_m, value; };

class LineProfile {
 public:
  LineProfile() = default;
  LineProfile(std::vector<GradeSection> grades, std::vector<CurveSection> curves,
              std::vector<LimitSection> limits = {});
  // {"grades":[{"from_m","to_m","permille"}], "curves":[{"from_m","to_m","radius_m"}],
  //  "limits":[{"from_m","to_m","limit_kmh"}]} (the scenario's "line" object).
  static LineProfile from_json(const nlohmann::json& j);

  // 0 outside every section. Lookups are O(log n); `hint` (an index kept by
  // the caller per vehicle) makes sequential lookups O(1).
  double grade_permille(double pos_m, std::size_t* hint = nullptr) const;
  double curve_radius_m(double pos_m, std::size_t* hint = nullptr) const;  // 0 = straight
  // The piece holding pos_m, so a caller can keep the value until it leaves
  // it (the simulator's per-vehicle load cache); value as the lookups above.
  LinePiece grade_piece(double pos_m, std::size_t* hint = nullptr) const;
  LinePiece curve_piece(double pos_m, std::size_t* hint = nullptr) const;
  double limit_kmh(double pos_m) const;  // +inf when unset
  // Height relative to position 0 (m), integral of the grade: for potential energy.
  double height_m(double pos_m) const;

  const std::vector<GradeSection>& grades() const { return grades_; }
  const std::vector<CurveSection>& curves() const { return curves_; }
  const std::vector<LimitSection>& limits() const { return limits_; }

 private:
  std::vector<GradeSection> grades_;  // sorted, non-overlapping
  std::vector<CurveSection> curves_;
  std::vector<LimitSection> limits_;
  std::vector<double> height_at_from_;  // height at grades_[k].from_m
};

}  // namespace ltd::engine
