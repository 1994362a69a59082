#include "engine/analysis/scoring.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace ltd::analysis {
namespace {

// (max − x) / (max − min) over the present values; 1 when they are all equal.
double normalise(double x, double lo, double hi) {
  if (std::isnan(x)) return kNaN;
  if (!(hi > lo)) return 1.0;
  return (hi - x) / (hi - lo);
}

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Range {
  double lo = kNaN, hi = kNaN;
  void add(double x) {
    if (std::isnan(x)) return;
    lo = std::isnan(lo) ? x : std::min(lo, x);
    hi = std::isnan(hi) ? x : std::max(hi, x);
  }
};

}  // namespace

ScoreProfile ScoreProfile::safety_first() { return {"safety_first", 0.4, 0.25, 0.25, 0.1}; }
ScoreProfile ScoreProfile::energy_first() { return {"energy_first", 0.2, 0.5, 0.2, 0.1}; }

ScoreProfile ScoreProfile::builtin(const std::string& name) {
  if (name == "safety_first") return safety_first();
  if (name == "energy_first") return energy_first();
  throw std::invalid_argument("unknown score profile '" + name +
                              "' (built in: safety_first, energy_first)");
}

void ScoreProfile::validate() const {
  for (double w : {w_f, w_e, w_t, w_m}) {
    if (!(w >= 0.0) || !std::isfinite(w)) {
      throw std::invalid_argument("score profile '" + name + "': weights must be >= 0");
    }
  }
  const double sum = w_f + w_e + w_t + w_m;
  if (std::abs(sum - 1.0) > 1e-6) {
    throw std::invalid_argument("score profile '" + name + "': weights sum to " +
                                std::to_string(sum) + ", not 1");
  }
}

ScoreProfile ScoreProfile::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw std::invalid_argument("score profile: expected a JSON object");
  ScoreProfile p;
  p.name = j.value("name", std::string("custom"));
  auto weight = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number()) {
      throw std::invalid_argument(std::string("score profile: missing number '") + key + "'");
    }
    return j[key].get<double>();
  };
  p.w_f = weight("w_f");
  p.w_e = weight("w_e");
  p.w_t = weight("w_t");
  p.w_m = weight("w_m");
  p.validate();
  return p;
}

std::vector<SceneScore> score_scenes(std::span<const SceneIndicators> trips,
                                     const ScoreProfile& profile) {
  profile.validate();
  // A passage without any force indicator (not reconstructed) is never put
  // beside reconstructed ones: it would take part 0 for what could not be
  // computed, and rank last for it.
  auto force_free = [](const SceneIndicators& t) {
    return std::isnan(t.f_cmax_kn) && std::isnan(t.w_t_kwh);
  };
  using Key = std::tuple<std::string, std::string, bool>;
  std::map<Key, std::vector<std::size_t>> cohorts;
  for (std::size_t i = 0; i < trips.size(); ++i) {
    cohorts[{trips[i].scene_id, trips[i].train_class, force_free(trips[i])}].push_back(i);
  }
  const double wtm = profile.w_t + profile.w_m;
  std::vector<SceneScore> out(trips.size());
  for (const auto& [key, members] : cohorts) {
    std::vector<double> runs;
    for (std::size_t i : members) {
      if (!std::isnan(trips[i].t_r_s)) runs.push_back(trips[i].t_r_s);
    }
    const double plan_default = median(runs);
    std::vector<double> dev(trips.size(), kNaN);
    Range rf, re, rt;
    for (std::size_t i : members) {
      const auto& t = trips[i];
      const double plan = std::isnan(t.t_plan_s) ? plan_default : t.t_plan_s;
      dev[i] = std::abs(t.t_r_s - plan);
      if (!t.beyond_gear_capacity()) rf.add(std::abs(t.f_cmax_kn));
      re.add(t.w_t_kwh);
      rt.add(dev[i]);
    }
    for (std::size_t i : members) {
      const auto& t = trips[i];
      SceneScore& s = out[i];
      s.trip_id = t.trip_id;
      s.scene_id = t.scene_id;
      s.train_class = t.train_class;
      s.profile = profile.name;
      s.cohort_size = static_cast<int>(members.size());
      s.safety_failed = t.beyond_gear_capacity();
      if (s.safety_failed) {
        s.safety_failure = "beyond the draft gear's capacity: " +
                           std::to_string(t.gear_solid_connections) + " connection(s) solid, " +
                           std::to_string(t.gear_over_limit_connections) +
                           " over the coupler limit";
      }
      s.n_f = s.safety_failed ? 0.0 : normalise(std::abs(t.f_cmax_kn), rf.lo, rf.hi);
      s.n_e = normalise(t.w_t_kwh, re.lo, re.hi);
      s.n_t = normalise(dev[i], rt.lo, rt.hi);
      if (std::isnan(s.n_f)) s.missing.push_back("f_cmax");
      if (std::isnan(s.n_e)) s.missing.push_back("w_t");
      if (std::isnan(s.n_t)) s.missing.push_back("t_r");
      s.force_free = std::get<2>(key);
      // Force-free: the weights of what can be measured, rescaled to sum to 1.
      const double scale = s.force_free && wtm > 0.0 ? 1.0 / wtm : 1.0;
      s.part_f = std::isnan(s.n_f) ? 0.0 : profile.w_f * s.n_f;
      s.part_e = std::isnan(s.n_e) ? 0.0 : profile.w_e * s.n_e;
      s.part_t = std::isnan(s.n_t) ? 0.0 : scale * profile.w_t * s.n_t;
      s.part_m = scale * profile.w_m * (t.omega_m ? 1.0 : 0.0);
      s.total = s.part_f + s.part_e + s.part_t + s.part_m;
    }
  }
  return out;
}

void to_json(nlohmann::json& j, const SceneIndicators& s) {
  j = {{"trip_id", s.trip_id},     {"scene_id", s.scene_id}, {"train_class", s.train_class},
       {"driver_id", s.driver_id}, {"f_cmax_kn", s.f_cmax_kn}, {"w_t_kwh", s.w_t_kwh},
       {"t_r_s", s.t_r_s},         {"t_plan_s", s.t_plan_s}, {"omega_m", s.omega_m},
       {"gear_solid_connections", s.gear_solid_connections},
       {"gear_over_limit_connections", s.gear_over_limit_connections},
       {"beyond_gear_capacity", s.beyond_gear_capacity()}};
}

void to_json(nlohmann::json& j, const ScoreProfile& p) {
  j = {{"name", p.name}, {"w_f", p.w_f}, {"w_e", p.w_e}, {"w_t", p.w_t}, {"w_m", p.w_m}};
}

void to_json(nlohmann::json& j, const SceneScore& s) {
  j = {{"trip_id", s.trip_id},
       {"scene_id", s.scene_id},
       {"train_class", s.train_class},
       {"profile", s.profile},
       {"cohort_size", s.cohort_size},
       {"normalised", {{"f", s.n_f}, {"e", s.n_e}, {"t", s.n_t}}},
       {"parts", {{"f", s.part_f}, {"e", s.part_e}, {"t", s.part_t}, {"m", s.part_m}}},
       {"total", s.total},
       {"missing", s.missing},
       {"force_free", s.force_free},
       {"safety_failed", s.safety_failed}};
  if (s.safety_failed) j["safety_failure"] = s.safety_failure;
}

}  // namespace ltd::analysis
