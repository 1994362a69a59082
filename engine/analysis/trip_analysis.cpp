#include "engine/analysis/trip_analysis.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace ltd::analysis {

std::string train_class_of(const analysis::TripHeader& h) {
  return cohort_class(classify_train(h));
}

std::vector<BrakeCycle> find_trip_cycles(const ControlTimeline& tl,
                                         const KeyPointOptions& options) {
  if (tl.samples.empty()) return {};
  ScenePassage whole;
  whole.entered = true;
  whole.t_enter_s = tl.samples.front().t_s;
  whole.t_exit_s = tl.samples.back().t_s;
  std::vector<BrakeCycle> cycles = find_cycles(tl, Scene{}, whole, KmPostFrame{}, options);
  for (BrakeCycle& c : cycles)
    for (KeyPoint* k : {&c.b, &c.c_prime, &c.c, &c.c_dprime, &c.d}) k->position_m = kNaN;
  return cycles;
}

TripAnalysis analyze_trip(const TripInput& in, const AnalysisOptions& o) {
  if (!in.header) throw std::invalid_argument("analyze_trip: header is required");
  TripAnalysis out;
  out.trip_id = in.trip_id;
  out.train = classify_train(*in.header, o.rules, o.train_class);
  out.train_class = in.train_class.empty() ? cohort_class(out.train) : in.train_class;
  const RuleOptions rules = rules_for_class(o.rules, out.train);
  out.timeline = build_timeline(*in.header, in.rows, o.timeline);
  CheckInput ci;
  ci.timeline = &out.timeline;
  ci.rows = in.rows;
  ci.header = in.header;
  ci.train = &out.train;
  out.checks = run_checks(ci, rules, o.checks);
  if (!in.line) {
    out.has_line = false;
    out.forces.reason = in.no_line_reason.empty() ? "no line profile" : in.no_line_reason;
    out.cycles = find_trip_cycles(out.timeline, rules.key_points);
    set_scene_checks(out.checks, false, out.forces.reason, {});
    out.violations = violations_of(out.checks);
    return out;
  }
  if (!in.train) {
    out.forces.reason = in.no_train_reason.empty() ? "no consist" : in.no_train_reason;
  } else if (!o.reconstruct) {
    out.forces.reason = "reconstruction switched off";
  } else {
    out.forces.available = true;
  }
  std::vector<SceneCheckInput> scene_checks;
  for (const Scene& sc : detect_long_downgrades(*in.line, in.line_id, in.frame, o.scenes)) {
    SceneResult r;
    r.scene = sc;
    r.passage = find_passage(out.timeline, sc, in.frame);
    if (!r.passage.entered) continue;
    r.cycles = find_cycles(out.timeline, sc, r.passage, in.frame, rules.key_points);
    double f_cmax = kNaN;
    SceneCheckInput sci;
    sci.scene_id = sc.id;
    sci.t_s = r.passage.t_enter_s;
    sci.km_post_m = out.timeline.km_post_at(r.passage.t_enter_s);
    if (o.reconstruct && in.train && r.passage.complete) {
      r.reconstruction = reconstruct_scene(out.timeline, sc, r.passage, in.frame, *in.train,
                                           *in.line, o.reconstruction);
      if (r.reconstruction->ok) {
        f_cmax = r.reconstruction->f_cmax_kn;
        const engine::GearCapacityReport& g = r.reconstruction->gear_capacity;
        r.indicators.gear_solid_connections = static_cast<int>(g.solid_connections());
        r.indicators.gear_over_limit_connections = static_cast<int>(g.over_limit_connections());
        const CouplerPeak& p =
            std::abs(r.reconstruction->max_compressive.force_kn) > r.reconstruction->max_tensile.force_kn
                ? r.reconstruction->max_compressive
                : r.reconstruction->max_tensile;
        sci.reconstructed = true;
        for (auto& v : check_coupler_force(sc.id, p.force_kn, p.t_s, p.km_post_m, rules))
          sci.coupler = std::move(v);
      }
    }
    r.conformance = check_conformance(out.timeline, r.passage, r.cycles, f_cmax, o.conformance);
    sci.conformance = r.conformance;
    scene_checks.push_back(std::move(sci));
    SceneIndicators& ind = r.indicators;
    ind.trip_id = in.trip_id;
    ind.scene_id = sc.id;
    ind.train_class = out.train_class;
    ind.driver_id = in.header->driver_id.value_or("");
    ind.f_cmax_kn = f_cmax;
    ind.w_t_kwh = r.reconstruction && r.reconstruction->ok ? r.reconstruction->w_t_kwh : kNaN;
    ind.t_r_s = r.passage.running_time_s;
    if (auto it = in.planned_running_time_s.find(sc.id); it != in.planned_running_time_s.end()) {
      ind.t_plan_s = it->second;
    }
    ind.omega_m = r.conformance.omega_m;
    out.scenes.push_back(std::move(r));
  }
  set_scene_checks(out.checks, true, out.forces.available ? "" : out.forces.reason, scene_checks);
  out.violations = violations_of(out.checks);
  return out;
}

void to_json(nlohmann::json& j, const SceneResult& s) {
  j = {{"scene", s.scene},
       {"passage", s.passage},
       {"cycles", s.cycles},
       {"conformance", s.conformance},
       {"indicators", s.indicators}};
  j["reconstruction"] = s.reconstruction ? nlohmann::json(*s.reconstruction) : nlohmann::json();
}

void to_json(nlohmann::json& j, const TripAnalysis& t) {
  j = {{"trip_id", t.trip_id},
       {"train_class", t.train_class},
       {"train", t.train},
       {"timeline", t.timeline},
       {"forces", {{"available", t.forces.available},
                   {"reason", t.forces.available ? nlohmann::json() : nlohmann::json(t.forces.reason)}}},
       {"scenes", t.scenes},
       {"checks", t.checks},
       {"violations", t.violations}};
  if (!t.has_line) j["cycles"] = t.cycles;
}

}  // namespace ltd::analysis
