#include "engine/analysis/rules.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace ltd::analysis {
namespace {

std::string fmt(const char* f, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

}  // namespace

std::vector<RuleViolation> check_coupler_force(const std::string& scene_id, double force_kn,
                                               double t_s, double km_post_m,
                                               const RuleOptions& o) {
  std::vector<RuleViolation> out;
  if (std::isnan(force_kn) || std::abs(force_kn) <= o.coupler_force_limit_kn) return out;
  RuleViolation v;
  v.rule = "coupler_force_high";
  v.t_s = t_s;
  v.km_post_m = km_post_m;
  v.value = force_kn;
  v.limit = o.coupler_force_limit_kn;
  v.unit = "kN";
  v.message = fmt("coupler force %.0f kN beyond %.0f kN (reconstructed)", force_kn,
                  o.coupler_force_limit_kn);
  v.scene_id = scene_id;
  out.push_back(v);
  return out;
}

Conformance check_conformance(const ControlTimeline& tl, const ScenePassage& passage,
                              const std::vector<BrakeCycle>& cycles, double max_force_kn,
                              const ConformanceOptions& o) {
  Conformance c;
  auto fail = [&](const char* check, int cycle, double value, double limit) {
    c.failed.push_back({check, cycle, value, limit});
  };
  for (std::size_t i = 0; i < cycles.size(); ++i) {
    const BrakeCycle& y = cycles[i];
    const int ci = static_cast<int>(i);
    if (y.emergency) fail("modular.no_emergency", ci, 1.0, 0.0);
    if (y.reduction_kpa < o.min_reduction_kpa) {
      fail("modular.reduction_min", ci, y.reduction_kpa, o.min_reduction_kpa);
    }
    if (y.reduction_kpa > o.max_reduction_kpa) {
      fail("modular.reduction_max", ci, y.reduction_kpa, o.max_reduction_kpa);
    }
    if (y.c.speed_kmh < o.min_release_speed_kmh) {
      fail("modular.release_speed", ci, y.c.speed_kmh, o.min_release_speed_kmh);
    }
    if (!std::isnan(y.limit_at_b_kmh) && y.b.speed_kmh >= y.limit_at_b_kmh) {
      fail("modular.braking_speed", ci, y.b.speed_kmh, y.limit_at_b_kmh);
    }
    if (!y.recharge_ok) fail("modular.recharge", ci, y.release_time_s, y.recharge_needed_s);
    const double n_min = std::min({y.n_b_cprime, y.n_cprime_cdprime, y.n_cdprime_d});
    if (!(n_min > 0.0)) fail("modular.eb_engaged", ci, n_min, 0.0);
    if (y.eb_max_level >= o.eb_full_level) {
      fail("modular.eb_not_full", ci, y.eb_max_level, o.eb_full_level);
    }
    if (y.eb_changes > o.max_eb_changes) {
      fail("modular.eb_changes", ci, y.eb_changes, o.max_eb_changes);
    }
    if (y.powered) fail("modular.no_powering", ci, 1.0, 0.0);
  }
  // Scene-wide: no overspeed and no full electric brake anywhere in the passage.
  if (passage.entered) {
    double worst_over = -1e300, worst_limit = kNaN, eb_max = 0.0;
    for (const auto& s : tl.samples) {
      if (s.t_s < passage.t_enter_s || s.t_s > passage.t_exit_s) continue;
      eb_max = std::max(eb_max, s.eb_level);
      if (!std::isnan(s.limit_kmh) && s.speed_kmh - s.limit_kmh > worst_over) {
        worst_over = s.speed_kmh - s.limit_kmh;
        worst_limit = s.limit_kmh;
      }
    }
    if (worst_over > 0.0) fail("modular.overspeed", -1, worst_limit + worst_over, worst_limit);
    if (cycles.empty() && eb_max >= o.eb_full_level) {
      fail("modular.eb_not_full", -1, eb_max, o.eb_full_level);
    }
  }
  if (!std::isnan(max_force_kn) && std::abs(max_force_kn) > o.coupler_force_limit_kn) {
    fail("modular.coupler_force", -1, max_force_kn, o.coupler_force_limit_kn);
  }
  c.omega_m = c.failed.empty() ? 1 : 0;
  return c;
}

void to_json(nlohmann::json& j, const RuleViolation& v) {
  j = {{"rule", v.rule},   {"t_s", v.t_s},     {"km_post_m", v.km_post_m},
       {"value", v.value}, {"limit", v.limit}, {"unit", v.unit},
       {"message", v.message}};
  if (v.application >= 0) j["application"] = v.application;
  if (!v.scene_id.empty()) j["scene_id"] = v.scene_id;
}

void to_json(nlohmann::json& j, const ConformanceFailure& f) {
  j = {{"check", f.check}, {"cycle", f.cycle}, {"value", f.value}, {"limit", f.limit}};
}

void to_json(nlohmann::json& j, const Conformance& c) {
  j = {{"omega_m", c.omega_m}, {"failed", c.failed}};
}

}  // namespace ltd::analysis
