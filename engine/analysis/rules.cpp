#include "engine/analysis/rules.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>

namespace ltd::analysis {
namespace {

std::string fmt(const char* f, double a) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}

std::string fmt(const char* f, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

RuleViolation at_sample(const Sample& s, std::string rule, double value, double limit,
                        std::string unit, std::string message, int application = -1) {
  RuleViolation v;
  v.rule = std::move(rule);
  v.t_s = s.t_s;
  v.km_post_m = s.km_post_m;
  v.value = value;
  v.limit = limit;
  v.unit = std::move(unit);
  v.message = std::move(message);
  v.application = application;
  return v;
}

// Calls on_episode(first, end) for every maximal run of samples satisfying
// pred; `end` is the first sample after the run (samples.size() at the end).
void episodes(const std::vector<Sample>& S, const std::function<bool(const Sample&)>& pred,
              const std::function<void(std::size_t, std::size_t)>& on_episode) {
  std::size_t k = 0;
  while (k < S.size()) {
    if (!pred(S[k])) {
      ++k;
      continue;
    }
    std::size_t e = k;
    while (e < S.size() && pred(S[e])) ++e;
    on_episode(k, e);
    k = e;
  }
}

double episode_duration(const std::vector<Sample>& S, std::size_t first, std::size_t end) {
  const double t_end = end < S.size() ? S[end].t_s : S.back().t_s;
  return t_end - S[first].t_s;
}

}  // namespace

std::vector<RuleViolation> check_rules(const ControlTimeline& tl, const RuleOptions& o) {
  std::vector<RuleViolation> out;
  const auto& S = tl.samples;
  const auto& A = tl.applications;
  const double std_kpa = tl.standard_kpa;
  const double max_cumulative = std_kpa >= 550.0 ? o.max_cumulative_reduction_kpa_600
                                                  : o.max_cumulative_reduction_kpa_500;

  for (std::size_t i = 0; i < A.size(); ++i) {
    const Application& a = A[i];
    const int ai = static_cast<int>(i);
    const Sample& sb = S[a.start_row];
    // A standstill brake test (an emergency test included) is a test, not a
    // running brake: none of the running-brake rules applies to it.
    if (a.standstill) {
    } else if (a.emergency) {
      out.push_back(at_sample(sb, "emergency_application", a.speed_kmh, kNaN, "km/h",
                              fmt("emergency application at %.0f km/h", a.speed_kmh),
                              ai));
    } else {
      if (a.initial_reduction_kpa < o.min_initial_reduction_kpa) {
        out.push_back(at_sample(sb, "initial_reduction_low", a.initial_reduction_kpa,
                                o.min_initial_reduction_kpa, "kPa",
                                fmt("initial reduction %.0f kPa below %.0f kPa",
                                    a.initial_reduction_kpa, o.min_initial_reduction_kpa),
                                ai));
      }
      // The reduction made while running: a further reduction after the train
      // has stopped (holding it) is no running brake.
      const ReductionStep* deepest = nullptr;
      for (const ReductionStep& st : a.steps)
        if (S[st.row].speed_kmh > o.moving_kmh &&
            (!deepest || st.reduction_kpa > deepest->reduction_kpa))
          deepest = &st;
      if (deepest && deepest->reduction_kpa > max_cumulative) {
        out.push_back(at_sample(S[deepest->row], "cumulative_reduction_high",
                                deepest->reduction_kpa, max_cumulative, "kPa",
                                fmt("cumulative reduction %.0f kPa above %.0f kPa",
                                    deepest->reduction_kpa, max_cumulative),
                                ai));
      }
    }
    if (a.released && !a.standstill && a.release_speed_kmh > o.moving_kmh &&
        a.release_speed_kmh < o.min_release_speed_kmh) {
      char msg[160];
      std::snprintf(msg, sizeof msg, "release at %.0f km/h below %.0f km/h (%s)",
                    a.release_speed_kmh, o.min_release_speed_kmh, o.train_class_label.c_str());
      out.push_back(at_sample(S[a.release_row], "release_speed_low", a.release_speed_kmh,
                              o.min_release_speed_kmh, "km/h", msg, ai));
    }
    if (a.released) {
      // Powering within the window after the release start.
      for (std::size_t k = a.release_row; k < S.size(); ++k) {
        const double dt = S[k].t_s - a.release_t_s;
        if (dt > o.powering_after_release_s) break;
        if (S[k].traction_level > 0.0) {
          out.push_back(at_sample(S[k], "powering_after_release", dt, o.powering_after_release_s,
                                  "s",
                                  fmt("traction %.2f s after the release (limit %.0f s)", dt,
                                      o.powering_after_release_s),
                                  ai));
          break;
        }
      }
      // Re-application before the auxiliary reservoirs are recharged.
      if (i + 1 < A.size() && !A[i + 1].standstill) {
        const double gap = A[i + 1].t_s - a.release_t_s;
        const double need = recharge_time_s(o.key_points, a.reduction_kpa);
        if (gap < need) {
          out.push_back(at_sample(S[A[i + 1].start_row], "recharge_incomplete", gap, need, "s",
                                  fmt("re-application %.0f s after the release, recharge of "
                                      "the reduction needs %.0f s",
                                      gap, need),
                                  static_cast<int>(i + 1)));
        }
      }
    }
  }

  episodes(S, [&](const Sample& s) { return s.eb_level >= o.eb_full_level; },
           [&](std::size_t f, std::size_t) {
             out.push_back(at_sample(S[f], "eb_full_level", S[f].eb_level, o.eb_full_level, "",
                                     fmt("electric brake at full level %.2f (limit < %.2f)",
                                         S[f].eb_level, o.eb_full_level)));
           });
  episodes(S,
           [&](const Sample& s) { return !std::isnan(s.limit_kmh) && s.speed_kmh > s.limit_kmh; },
           [&](std::size_t f, std::size_t e) {
             std::size_t worst = f;
             for (std::size_t k = f; k < e; ++k) {
               if (S[k].speed_kmh - S[k].limit_kmh > S[worst].speed_kmh - S[worst].limit_kmh) {
                 worst = k;
               }
             }
             auto v = at_sample(S[f], "overspeed", S[worst].speed_kmh, S[worst].limit_kmh, "km/h",
                                fmt("speed %.0f km/h over the limit %.0f km/h",
                                    S[worst].speed_kmh, S[worst].limit_kmh));
             out.push_back(v);
           });
  episodes(S,
           [&](const Sample& s) {
             return s.speed_kmh > o.dragging_min_speed_kmh && !std::isnan(s.pipe_kpa) &&
                    s.pipe_kpa >= std_kpa - o.dragging_pipe_band_kpa &&
                    !std::isnan(s.cylinder_kpa) && s.cylinder_kpa >= o.dragging_cylinder_kpa;
           },
           [&](std::size_t f, std::size_t e) {
             const double d = episode_duration(S, f, e);
             if (d > o.dragging_duration_s) {
               out.push_back(at_sample(S[f], "dragging_brake", d, o.dragging_duration_s, "s",
                                       fmt("brakes dragging for %.0f s (limit %.0f s)", d,
                                           o.dragging_duration_s)));
             }
           });
  episodes(S,
           [&](const Sample& s) {
             return !std::isnan(s.pipe_kpa) && s.pipe_kpa > std_kpa + o.pipe_over_standard_kpa;
           },
           [&](std::size_t f, std::size_t e) {
             double worst = 0.0;
             for (std::size_t k = f; k < e; ++k) worst = std::max(worst, S[k].pipe_kpa);
             out.push_back(at_sample(S[f], "pipe_over_standard", worst,
                                     std_kpa + o.pipe_over_standard_kpa, "kPa",
                                     fmt("brake pipe %.0f kPa above standard + 50 (%.0f kPa)",
                                         worst, std_kpa + o.pipe_over_standard_kpa)));
           });
  episodes(S,
           [&](const Sample& s) {
             return !std::isnan(s.pipe_kpa) && s.pipe_kpa < o.pipe_low_kpa &&
                    s.speed_kmh > o.moving_kmh;
           },
           [&](std::size_t f, std::size_t e) {
             double worst = S[f].pipe_kpa;
             for (std::size_t k = f; k < e; ++k) worst = std::min(worst, S[k].pipe_kpa);
             out.push_back(at_sample(S[f], "pipe_low_moving", worst, o.pipe_low_kpa, "kPa",
                                     fmt("brake pipe %.0f kPa below %.0f kPa while moving", worst,
                                         o.pipe_low_kpa)));
           });
  for (const auto& s : S) {
    if (s.neutral_section && (s.traction_level > 0.0 || s.eb_level > 0.0)) {
      const double lvl = std::max(s.traction_level, s.eb_level);
      out.push_back(at_sample(s, "neutral_section_handle", lvl, 0.0, "",
                              fmt("neutral section passed with the handle at %.2f", lvl)));
    }
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const RuleViolation& a, const RuleViolation& b) { return a.t_s < b.t_s; });
  return out;
}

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
