// Line profile along the direction of travel: grade / curve / limit sections,
// half-open [from_m, to_m), sorted and non-overlapping; height = ∫ i/1000 dx.
#include "engine/line.h"

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace ltd::engine {
namespace {

template <class S>
void sort_and_check(std::vector<S>& v, const char* what) {
  std::sort(v.begin(), v.end(), [](const S& a, const S& b) { return a.from_m < b.from_m; });
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (!(v[k].to_m > v[k].from_m))
      throw std::invalid_argument(std::string("line: ") + what +
                                  " section with to_m <= from_m at " + std::to_string(v[k].from_m) +
                                  " m");
    if (k > 0 && v[k].from_m < v[k - 1].to_m)
      throw std::invalid_argument(std::string("line: overlapping ") + what + " sections at " +
                                  std::to_string(v[k].from_m) + " m");
  }
}

// Index of the section containing pos (from <= pos < to), or npos. `hint` holds
// the index of the last section found for this caller: sequential lookups test
// it and its neighbours first, so they are O(1).
template <class S>
std::size_t locate(const std::vector<S>& v, double pos, std::size_t* hint) {
  constexpr std::size_t npos = std::numeric_limits<std::size_t>::max();
  if (v.empty()) return npos;
  auto inside = [&](std::size_t k) { return v[k].from_m <= pos && pos < v[k].to_m; };
  if (hint && *hint < v.size()) {
    const std::size_t h = *hint;
    if (inside(h)) return h;
    if (h + 1 < v.size() && inside(h + 1)) return *hint = h + 1;
    if (h > 0 && inside(h - 1)) return *hint = h - 1;
    // In the gap after section h (or before the first one): no section, hint kept.
    const bool after_h = v[h].to_m <= pos && (h + 1 == v.size() || pos < v[h + 1].from_m);
    if (after_h || (h == 0 && pos < v[0].from_m)) return npos;
  }
  auto it =
      std::upper_bound(v.begin(), v.end(), pos, [](double p, const S& s) { return p < s.from_m; });
  if (it == v.begin()) {
    if (hint) *hint = 0;
    return npos;
  }
  const std::size_t k = static_cast<std::size_t>(it - v.begin()) - 1;
  if (hint) *hint = k;
  return inside(k) ? k : npos;
}

// The section holding pos, or the gap around it (value 0).
template <class S, class Value>
LinePiece piece(const std::vector<S>& v, double pos, std::size_t* hint, Value value) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  std::size_t local = 0;
  if (!hint) hint = &local;
  const std::size_t k = locate(v, pos, hint);
  if (k < v.size()) return {v[k].from_m, v[k].to_m, value(v[k])};
  if (v.empty()) return {-inf, inf, 0.0};
  if (pos < v.front().from_m) return {-inf, v.front().from_m, 0.0};
  // locate leaves the hint at the last section starting at or before pos.
  const std::size_t h = *hint;
  return {v[h].to_m, h + 1 < v.size() ? v[h + 1].from_m : inf, 0.0};
}

double num(const nlohmann::json& j, const char* key) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_number())
    throw std::invalid_argument(std::string("line: missing number \"") + key + "\"");
  return it->get<double>();
}

}  // namespace

LineProfile::LineProfile(std::vector<GradeSection> grades, std::vector<CurveSection> curves,
                         std::vector<LimitSection> limits)
    : grades_(std::move(grades)), curves_(std::move(curves)), limits_(std::move(limits)) {
  sort_and_check(grades_, "grade");
  sort_and_check(curves_, "curve");
  sort_and_check(limits_, "limit");
  for (const auto& c : curves_)
    if (!(c.radius_m > 0.0)) throw std::invalid_argument("line: curve radius must be > 0");
  for (const auto& l : limits_)
    if (!(l.limit_kmh > 0.0)) throw std::invalid_argument("line: speed limit must be > 0");
  // G(x): integral of the grade from the first section's start; height = G(x) − G(0).
  std::vector<double> g(grades_.size(), 0.0);
  for (std::size_t k = 1; k < grades_.size(); ++k)
    g[k] =
        g[k - 1] + grades_[k - 1].permille * 1e-3 * (grades_[k - 1].to_m - grades_[k - 1].from_m);
  height_at_from_ = g;
  const double g0 = height_m(0.0);
  for (double& h : height_at_from_) h -= g0;
}

LineProfile LineProfile::from_json(const nlohmann::json& j) {
  std::vector<GradeSection> grades;
  std::vector<CurveSection> curves;
  std::vector<LimitSection> limits;
  if (auto it = j.find("grades"); it != j.end())
    for (const auto& s : *it)
      grades.push_back({num(s, "from_m"), num(s, "to_m"), num(s, "permille")});
  if (auto it = j.find("curves"); it != j.end())
    for (const auto& s : *it)
      curves.push_back({num(s, "from_m"), num(s, "to_m"), num(s, "radius_m")});
  if (auto it = j.find("limits"); it != j.end())
    for (const auto& s : *it)
      limits.push_back({num(s, "from_m"), num(s, "to_m"), num(s, "limit_kmh")});
  return LineProfile(std::move(grades), std::move(curves), std::move(limits));
}

double LineProfile::grade_permille(double pos_m, std::size_t* hint) const {
  const std::size_t k = locate(grades_, pos_m, hint);
  return k < grades_.size() ? grades_[k].permille : 0.0;
}

double LineProfile::curve_radius_m(double pos_m, std::size_t* hint) const {
  const std::size_t k = locate(curves_, pos_m, hint);
  return k < curves_.size() ? curves_[k].radius_m : 0.0;
}

LinePiece LineProfile::grade_piece(double pos_m, std::size_t* hint) const {
  return piece(grades_, pos_m, hint, [](const GradeSection& g) { return g.permille; });
}

LinePiece LineProfile::curve_piece(double pos_m, std::size_t* hint) const {
  return piece(curves_, pos_m, hint, [](const CurveSection& c) { return c.radius_m; });
}

double LineProfile::limit_kmh(double pos_m) const {
  const std::size_t k = locate(limits_, pos_m, nullptr);
  return k < limits_.size() ? limits_[k].limit_kmh : std::numeric_limits<double>::infinity();
}

double LineProfile::height_m(double pos_m) const {
  if (grades_.empty()) return 0.0;
  auto it = std::upper_bound(grades_.begin(), grades_.end(), pos_m,
                             [](double p, const GradeSection& s) { return p < s.from_m; });
  if (it == grades_.begin()) return height_at_from_.front();  // before the first section: flat
  const std::size_t k = static_cast<std::size_t>(it - grades_.begin()) - 1;
  const GradeSection& s = grades_[k];
  const double along = std::min(pos_m, s.to_m) - s.from_m;  // flat in a gap after the section
  return height_at_from_[k] + s.permille * 1e-3 * along;
}

}  // namespace ltd::engine
