#include "engine/analysis/reconstruction.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <nlohmann/json.hpp>
#include <optional>

#include "engine/scenario.h"
#include "engine/units.h"

namespace ltd::analysis {
namespace {

using engine::BrakeCommand;

struct Span {
  double t0 = 0.0, t1 = 0.0;
};

// Speed errors (sim − record, km/h) at recorded rows.
struct ErrorSum {
  double sq = 0.0, abs = 0.0, max = 0.0;
  int rows = 0;
  void add(double e) {
    sq += e * e;
    abs += std::abs(e);
    max = std::max(max, std::abs(e));
    ++rows;
  }
  double mean() const { return rows ? abs / rows : kNaN; }
};

// The speed the record stands for at sample i: the recorded value, less half
// a km/h in the direction of the change at a 速度变化 row (timeline.h).
double recorded_speed(const ControlTimeline& tl, std::size_t i) {
  const Sample& s = tl.samples[i];
  if (!s.speed_event || i == 0) return s.speed_kmh;
  const double prev = tl.samples[i - 1].speed_kmh;
  if (s.speed_kmh > prev) return s.speed_kmh - 0.5;
  if (s.speed_kmh < prev) return s.speed_kmh - (-0.5);
  return s.speed_kmh;
}

engine::InitialState initial_state(const ControlTimeline& tl, const KmPostFrame& frame,
                                   double t0) {
  engine::InitialState init;
  init.speed_ms = engine::kmh_to_ms(tl.speed_at(t0));
  init.head_position_m = frame.to_position_m(tl.km_post_at(t0));
  // The levels in force at t0, with their forces settled (the train has been
  // running like this; a ramp from zero would be a transient of our own).
  init.traction_level = tl.traction_level_at(t0);
  if (init.traction_level <= 0.0) init.electric_brake_level = tl.eb_level_at(t0);
  return init;
}

}  // namespace

// The driver's brake commands behind the recorded pressure drops. The record
// samples the equalising reservoir (or the pipe at the head) on every row
// while it falls toward the commanded reduction, first order with τ =
// pipe_service_tau_s (the engine's own law). Replaying every new minimum as a
// new command would let the simulated pressure trail the recorded one by
// about τ all through the drop: the brakes would act later than they did, the
// brake calibration would make up for it with a higher efficiency, and the
// run-in would come too late and too hard (seen on the 200-trip generated
// fleet: compressive peaks +6 % on average, +16 % at 70 kPa reductions).
// So each stage of an application (drops at most stage_gap_s apart) becomes
// one command of the stage's final reduction R at the time its first sample
// (t1, r1) implies: r1 = R (1 − e^{−(t1 − tc)/τ}), i.e. tc = t1 + τ ln(1 − r1/R),
// r1 taken at least half the 10 kPa recording quantum below R (a stage whose
// first sample is already R began at least that long before), and never
// before the row ahead of the first sample (which did not show the drop).
// Applications then start at their first command (brake windows, state at t0).
ControlTimeline with_inferred_brake_commands(const ControlTimeline& tl, double tau_s,
                                             double stage_gap_s) {
  constexpr double kHalfQuantumKpa = 5.0;  // LKJ pressures are multiples of 10 kPa
  ControlTimeline out = tl;
  out.events.clear();
  for (const ControlEvent& e : tl.events)
    if (e.kind != ControlKind::Service) out.events.push_back(e);
  for (Application& a : out.applications) {
    double base = 0.0;  // reduction of the previous stage
    for (std::size_t s = 0; s < a.steps.size();) {
      std::size_t end = s;  // last step of the stage
      while (end + 1 < a.steps.size() && a.steps[end + 1].t_s - a.steps[end].t_s <= stage_gap_s)
        ++end;
      const ReductionStep& first = a.steps[s];
      const double stage = a.steps[end].reduction_kpa - base;
      double tc = first.t_s;
      if (tau_s > 0.0 && stage > kHalfQuantumKpa) {
        const double r1 = std::min(first.reduction_kpa - base, stage - kHalfQuantumKpa);
        tc = first.t_s + tau_s * std::log1p(-std::max(0.0, r1) / stage);
        const double before = first.row > 0 ? tl.samples[first.row - 1].t_s : first.t_s;
        tc = std::max(tc, std::min(before, first.t_s));
      }
      const Sample& row = tl.samples[first.row];
      out.events.push_back({ControlKind::Service, first.row, tc, row.km_post_m, row.speed_kmh,
                            a.steps[end].reduction_kpa, a.standstill});
      if (s == 0) a.t_s = std::min(a.t_s, tc);
      base = a.steps[end].reduction_kpa;
      s = end + 1;
    }
  }
  std::stable_sort(out.events.begin(), out.events.end(),
                   [](const ControlEvent& x, const ControlEvent& y) { return x.t_s < y.t_s; });
  return out;
}

namespace {

// A simulation driven by the recorded controls from the recorded state at t0.
// Copyable: a copy is a snapshot (the calibration restarts windows from one).
class Replay {
 public:
  Replay(const ControlTimeline& tl, const KmPostFrame& frame, const engine::TrainSetup& setup,
         const engine::LineProfile& line, const engine::SimOptions& so, double t0)
      : tl_(&tl), t0_(t0), sim_(setup, line, so, initial_state(tl, frame, t0)) {
    head_half_ = 0.5 * setup.consist.vehicles.front().length_m;
    // Air brake applications in force at t0 (the levels are in the initial state),
    // with the reduction of the service commands the replay has issued by then
    // (the recorded steps, or the inferred stage commands: a start inside a
    // stage gets the stage's command, which the event loop below skips).
    for (const auto& a : tl.applications) {
      if (a.t_s > t0 || (a.released && a.release_t_s <= t0)) continue;
      if (a.emergency) {
        sim_.brake({BrakeCommand::Kind::Emergency, 0.0});
      } else {
        double red = 0.0;
        for (const ControlEvent& e : tl.events) {
          if (e.kind == ControlKind::Service && e.t_s >= a.t_s && e.t_s <= t0)
            red = std::max(red, e.value);
        }
        if (red > 0.0) sim_.brake({BrakeCommand::Kind::Service, red});
      }
    }
    while (ev_ < tl.events.size() && tl.events[ev_].t_s <= t0) ++ev_;
    row_ = tl.sample_at(t0);
    while (row_ < tl.samples.size() && tl.samples[row_].t_s < t0) ++row_;
  }

  double now() const { return t0_ + sim_.time_s(); }
  engine::Simulator& sim() { return sim_; }
  const engine::Simulator& sim() const { return sim_; }
  double head_position_m() const { return sim_.vehicle_position_m(0) + head_half_; }

  // Advances to trip time t_end: at each time, the controls due are applied and
  // the rows due are reported as row(index, simulated head speed km/h); then,
  // unless now >= t_end, one step is taken and after(trip time) called.
  template <class Row, class After>
  void run_to(double t_end, Row&& row, After&& after) {
    const auto& events = tl_->events;
    const auto& samples = tl_->samples;
    for (;;) {
      const double t = now();
      while (ev_ < events.size() && events[ev_].t_s <= t + 1e-9) {
        const ControlEvent& e = events[ev_++];
        switch (e.kind) {
          case ControlKind::Traction: sim_.set_traction_level(e.value); break;
          case ControlKind::ElectricBrake: sim_.set_electric_brake_level(e.value); break;
          case ControlKind::Idle: sim_.set_traction_level(0.0); break;
          case ControlKind::Service: sim_.brake({BrakeCommand::Kind::Service, e.value}); break;
          case ControlKind::Release: sim_.brake({BrakeCommand::Kind::Release, 0.0}); break;
          case ControlKind::Emergency: sim_.brake({BrakeCommand::Kind::Emergency, 0.0}); break;
        }
      }
      while (row_ < samples.size() && samples[row_].t_s <= t + 1e-9) {
        row(row_, engine::ms_to_kmh(sim_.vehicle_speed_ms(0)));
        ++row_;
      }
      if (t >= t_end - 1e-9) break;
      sim_.step();
      after(now());
    }
  }
  // Signed speed errors of the rows passed on the way to t_end.
  std::vector<double> errors_to(double t_end) {
    std::vector<double> e;
    run_to(
        t_end, [&](std::size_t i, double v) { e.push_back(v - recorded_speed(*tl_, i)); },
        [](double) {});
    return e;
  }
  void run_to(double t_end, ErrorSum& err) {
    run_to(
        t_end, [&](std::size_t i, double v) { err.add(v - recorded_speed(*tl_, i)); },
        [](double) {});
  }

 private:
  const ControlTimeline* tl_;
  double t0_;
  engine::Simulator sim_;
  std::size_t ev_ = 0, row_ = 0;
  double head_half_ = 0.0;
};

// Linearised least squares of one scale: errors e0 at the current value and
// e1 at value + delta; returns the step x (in units of delta) minimising
// Σ (e0 + x (e1 − e0))² + mu x² (mu: (0.1 km/h)² per row, so a scale that
// moves the rows by less than that stays put).
double ls_step(const std::vector<double>& e0, const std::vector<double>& e1) {
  const std::size_t n = std::min(e0.size(), e1.size());
  double num = 0.0, den = 0.01 * static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double d = e1[i] - e0[i];
    num += d * e0[i];
    den += d * d;
  }
  return den > 0.0 ? -num / den : 0.0;
}

double sse(const std::vector<double>& e) {
  double q = 0.0;
  for (double x : e) q += x * x;
  return q;
}

// One scale by two Gauss–Newton steps on the rows `errors(value)` returns:
// a forward difference at v0 gives v1, the secant through (v0, v1) gives v2;
// the value with the smallest squared error among v0, v0 + delta, v1, v2 is
// returned (bounded to [lo, hi]): always one of the values tried.
template <class Errors>
double fit_scale(Errors&& errors, double v0, double delta, double lo, double hi) {
  const auto e0 = errors(v0);
  const auto ed = errors(v0 + delta);
  double best = v0, best_q = sse(e0);
  if (sse(ed) < best_q) best = v0 + delta, best_q = sse(ed);
  if (e0.empty()) return v0;
  const double v1 = std::clamp(v0 + delta * ls_step(e0, ed), lo, hi);
  if (v1 == v0) return best;
  const auto e1 = errors(v1);
  if (sse(e1) < best_q) best = v1, best_q = sse(e1);
  const double v2 = std::clamp(v1 + (v1 - v0) * ls_step(e1, e0) * -1.0, lo, hi);
  if (std::abs(v2 - v1) > 1e-4 * std::abs(v1)) {
    const auto e2 = errors(v2);
    if (sse(e2) < best_q) best = v2, best_q = sse(e2);
  }
  return best;
}

// The consist with every wagon's mass scaled (locomotives are weighed; the
// payload is what the header's 总重 gets wrong).
engine::Consist scaled_payload(const engine::Consist& c, double scale) {
  engine::Consist out = c;
  for (auto& v : out.vehicles)
    if (v.type->kind != engine::VehicleKind::Locomotive) v.mass_kg *= scale;
  return out;
}

struct Calibration {
  double resistance_scale = 1.0;
  double mass_scale = 1.0;
  std::vector<BrakeCalibration> brake;
  double before_kmh = kNaN, after_kmh = kNaN;
  int runs = 0;
  bool applied = false;
};

// A replay stopped at some time with the errors of the rows it passed: a fit's
// trial, kept so the chosen one is carried on instead of replayed again.
struct Trial {
  double value = 0.0;
  Replay replay;
  std::vector<double> fit_rows;  // the errors the fit uses
  std::vector<double> all_rows;  // every row's error since the last commit
};

// The trial of `value` (fit_scale returns a value it tried).
Trial& tried(std::vector<Trial>& trials, double value) {
  for (Trial& t : trials)
    if (t.value == value) return t;
  throw std::logic_error("calibration: no trial of the chosen value");
}

// Calibration on the coarse consist (see ReconstructionOptions). Every value a
// fit tries is one replay; the committed run takes over the chosen trial's
// replay and rows (the same numbers as replaying it: a replay is
// deterministic and stopping it at a time and going on is the same run).
Calibration calibrate(const ControlTimeline& tl, const KmPostFrame& frame,
                      const engine::TrainSetup& setup, const engine::LineProfile& line,
                      const engine::SimOptions& fine_so, Span span,
                      const ReconstructionOptions& o) {
  Calibration c;
  engine::SimOptions so = fine_so;
  if (o.coarse_dt_s > 0.0) so.dt_s = o.coarse_dt_s;
  c.resistance_scale = setup.resistance_scale;
  engine::TrainSetup coarse = setup;
  coarse.consist = engine::coarse_consist(setup.consist, o.coarse_wagons_per_mass);

  // Application starts in the span (the brake windows).
  std::vector<double> starts;
  for (const auto& a : tl.applications) {
    if (!a.standstill && a.t_s > span.t0 && a.t_s < span.t1) starts.push_back(a.t_s);
  }
  std::sort(starts.begin(), starts.end());
  const double free_end = starts.empty() ? span.t1 : starts.front();
  const bool fit_free = o.free_parameter != "none" && free_end - span.t0 >= o.min_free_s;
  const bool mass = o.free_parameter == "mass";

  // Rows of a replay from t0 to t_end: all of them, and the free-running fit's
  // (the first skip_transient_s left out: the start from uniform speed and
  // centred slack has a short transient of its own).
  auto replay_free = [&](Trial& t, double t_end) {
    t.replay.run_to(
        t_end,
        [&](std::size_t i, double v) {
          const double e = v - recorded_speed(tl, i);
          t.all_rows.push_back(e);
          if (tl.samples[i].t_s >= span.t0 + o.skip_transient_s) t.fit_rows.push_back(e);
        },
        [](double) {});
  };

  // 0. The uncalibrated replay over the span; its part up to the first
  // application is the free-running fit's trial at the starting value.
  std::vector<Trial> free_trials;
  {
    Trial base{mass ? 1.0 : c.resistance_scale, Replay(tl, frame, coarse, line, so, span.t0), {},
               {}};
    ++c.runs;
    replay_free(base, free_end);
    free_trials.push_back(base);
    ErrorSum err;
    for (double e : base.all_rows) err.add(e);
    base.replay.run_to(span.t1, err);
    c.before_kmh = err.mean();
  }
  if (!o.calibrate || !(c.before_kmh > o.calibrate_above_kmh)) return c;

  // 1. The free-running force balance (grade, resistance, electric brake) on
  // the part before the first application: the payload (wagon mass scale) or
  // the running resistance scale, by linearised least squares.
  std::optional<Trial> committed;
  if (fit_free) {
    const double delta = mass ? 0.03 : 0.1;
    auto setup_for = [&](double value) {
      engine::TrainSetup s = coarse;
      if (mass) {
        s.consist = scaled_payload(coarse.consist, value);
      } else {
        s.resistance_scale = value;
      }
      return s;
    };
    auto trial = [&](double value) {
      for (const Trial& t : free_trials)
        if (t.value == value) return t.fit_rows;  // the base run, or a value tried twice
      Trial t{value, Replay(tl, frame, setup_for(value), line, so, span.t0), {}, {}};
      replay_free(t, free_end);
      free_trials.push_back(std::move(t));
      return free_trials.back().fit_rows;
    };
    const double v0 = free_trials.front().value;
    const double v = fit_scale(trial, v0, delta, mass ? o.mass_scale_min : o.scale_min,
                               mass ? o.mass_scale_max : o.scale_max);
    c.runs += static_cast<int>(free_trials.size()) - 1;  // v0 was the base run
    if (mass) {
      c.mass_scale = v;
      coarse.consist = scaled_payload(coarse.consist, c.mass_scale);
    } else {
      c.resistance_scale = v;
      coarse.resistance_scale = c.resistance_scale;
    }
    committed = std::move(tried(free_trials, v));
  } else {
    committed = std::move(free_trials.front());  // the uncalibrated start
  }

  // 2. One brake-efficiency scale per application, in time order: each window
  // (application start to the next start) restarts from the calibrated state
  // at its start.
  constexpr double kBrakeDelta = 0.2;
  const double nominal = setup.brake_efficiency_scale;
  ErrorSum after;
  Replay run = std::move(committed->replay);
  for (double e : committed->all_rows) after.add(e);
  committed.reset();
  for (std::size_t j = 0; j < starts.size(); ++j) {
    run.run_to(starts[j], after);
    const double end = j + 1 < starts.size() ? starts[j + 1] : span.t1;
    std::vector<Trial> window;
    auto errors = [&](double scale) {
      for (const Trial& t : window)
        if (t.value == scale) return t.all_rows;
      Trial t{scale, run, {}, {}};
      t.replay.sim().set_brake_efficiency_scale(scale);
      t.all_rows = t.replay.errors_to(end);
      window.push_back(std::move(t));
      return window.back().all_rows;
    };
    const double scale =
        fit_scale(errors, nominal, kBrakeDelta * nominal, o.brake_scale_min * nominal,
                  o.brake_scale_max * nominal);
    c.runs += static_cast<int>(window.size());
    Trial& chosen = tried(window, scale);
    run = std::move(chosen.replay);  // at `end`, brake efficiency `scale`
    for (double e : chosen.all_rows) after.add(e);
    c.brake.push_back({starts[j], scale, static_cast<int>(chosen.all_rows.size())});
  }
  run.run_to(span.t1, after);
  c.after_kmh = after.mean();
  c.applied = c.after_kmh < c.before_kmh;
  if (!c.applied) {
    c.resistance_scale = setup.resistance_scale;
    c.mass_scale = 1.0;
    c.brake.clear();
  }
  return c;
}

}  // namespace

double replay_start_s(const ControlTimeline& tl, const ScenePassage& passage,
                      const ReconstructionOptions& o) {
  double lead_in = o.lead_in_s;
  if (o.lead_in_traction_s > lead_in && tl.traction_level_at(passage.t_enter_s - lead_in) > 0.0)
    lead_in = o.lead_in_traction_s;
  const double t0 = passage.t_enter_s - lead_in;
  return tl.samples.empty() ? t0 : std::max(tl.samples.front().t_s, t0);
}

SceneReconstruction reconstruct_scene(const ControlTimeline& tl, const Scene& scene,
                                      const ScenePassage& passage, const KmPostFrame& frame,
                                      const engine::TrainSetup& setup_in,
                                      const engine::LineProfile& line,
                                      const ReconstructionOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  SceneReconstruction out;
  out.running_time_s = passage.running_time_s;
  if (!passage.entered || tl.samples.empty()) {
    out.error = "the record does not reach the scene";
    return out;
  }
  if (setup_in.consist.vehicles.size() < 2) {
    out.error = "no consist";
    return out;
  }
  engine::SimOptions so;
  so.integrator = o.integrator;
  so.dt_s = o.dt_s > 0.0 ? o.dt_s : engine::default_dt_s(o.integrator);
  so.tolerance_n = o.tolerance_n;
  so.max_iterations = o.max_iterations;
  so.predictor_evaluation = o.predictor_evaluation;
  out.dt_s = so.dt_s;
  const Span span{replay_start_s(tl, passage, o), passage.t_exit_s};
  out.t_start_s = span.t0;
  out.t_end_s = span.t1;
  try {
    // LOCOTROL: the record does not show the radio delay; the normal 2–3 s
    // (ltd-model §3) unless the setup knows better.
    engine::TrainSetup base = setup_in;
    if (base.locotrol_delay_s.empty() && base.consist.loco_groups > 1)
      base.locotrol_delay_s = {o.locotrol_delay_s};
    const ControlTimeline replay_tl =
        o.infer_brake_commands
            ? with_inferred_brake_commands(tl, base.brake.pipe_service_tau_s, o.brake_stage_gap_s)
            : tl;
    const Calibration cal = calibrate(replay_tl, frame, base, line, so, span, o);
    out.error_before_calibration_kmh = cal.before_kmh;
    out.error_after_calibration_kmh = cal.after_kmh;
    out.calibration_runs = cal.runs;
    out.calibrated = cal.applied;
    out.brake_calibration = cal.brake;
    engine::TrainSetup setup = base;
    setup.resistance_scale = cal.resistance_scale;
    if (cal.mass_scale != 1.0) setup.consist = scaled_payload(setup.consist, cal.mass_scale);
    out.resistance_scale = cal.resistance_scale;
    out.mass_scale = cal.mass_scale;

    // The full-consist run with the calibrated scales.
    Replay run(replay_tl, frame, setup, line, so, span.t0);
    engine::Simulator& sim = run.sim();
    const auto& veh = setup.consist.vehicles;
    const double t_enter = passage.t_enter_s, t_exit = passage.t_exit_s;
    const double a_pos = scene.from_m, exit_pos = scene.to_m;
    const double dt = so.dt_s;
    const int head_every = std::max(1, static_cast<int>(std::lround(0.1 / dt)));
    ErrorSum err;
    engine::GearCapacityLimits gear_limits;
    gear_limits.coupler_limit_n = o.coupler_limit_kn * 1e3;
    if (o.coupler_limit_kn != 2250.0)
      gear_limits.coupler_limit_source = "reconstruction option coupler_limit_kn";
    engine::GearCapacityMonitor gears(sim, gear_limits);
    CouplerPeak tensile, compressive;
    double sim_t_enter = kNaN, sim_t_exit = kNaN;
    bool energy_started = false;
    engine::EnergyLedger e0;
    double prev_head = run.head_position_m(), prev_t = run.now();
    long long step = 0;
    // Series bins.
    const double series_dt = o.series_step_s > 0.0 ? o.series_step_s : 1.0;
    double next_sample = std::ceil(t_enter / series_dt) * series_dt;
    double bin_max = 0.0, bin_min = 0.0;
    double worst_abs = 0.0;
    ReconstructionSeries& ser = out.series;
    ForceProfile& worst = out.worst;
    auto on_row = [&](std::size_t i, double v) { err.add(v - recorded_speed(tl, i)); };
    auto on_step = [&](double t_after) {
      ++step;
      if (t_after >= t_enter && t_after <= t_exit) {
        gears.observe(sim, dt, t_after);
        if (!energy_started) {
          e0 = sim.energy();
          energy_started = true;
        }
        const auto f = sim.coupler_force_n();
        std::size_t kmax = 0, kmin = 0;
        for (std::size_t k = 1; k < f.size(); ++k) {
          if (f[k] > f[kmax]) kmax = k;
          if (f[k] < f[kmin]) kmin = k;
        }
        auto place = [&](CouplerPeak& p, std::size_t k) {
          p.force_kn = engine::n_to_kn(f[k]);
          p.coupler = static_cast<int>(k) + 1;
          p.t_s = t_after;
          p.km_post_m = frame.to_km_post_m(sim.vehicle_position_m(k) - 0.5 * veh[k].length_m);
        };
        if (f[kmax] > 0.0 && f[kmax] > tensile.force_kn * 1e3) place(tensile, kmax);
        if (f[kmin] < 0.0 && f[kmin] < compressive.force_kn * 1e3) place(compressive, kmin);
        const double step_abs = std::max(f[kmax], -f[kmin]);
        if (step_abs > worst_abs) {
          worst_abs = step_abs;
          worst.kind = f[kmax] >= -f[kmin] ? "tensile" : "compressive";
          worst.t_s = t_after;
          worst.km_post_m = f[kmax] >= -f[kmin] ? tensile.km_post_m : compressive.km_post_m;
          worst.coupler_force_kn.resize(f.size());
          for (std::size_t k = 0; k < f.size(); ++k) worst.coupler_force_kn[k] = engine::n_to_kn(f[k]);
        }
        bin_max = std::max(bin_max, f[kmax]);
        bin_min = std::min(bin_min, f[kmin]);
        if (t_after >= next_sample - 1e-9) {
          ser.t_s.push_back(next_sample);
          ser.km_post_m.push_back(frame.to_km_post_m(run.head_position_m()));
          ser.speed_kmh.push_back(engine::ms_to_kmh(sim.vehicle_speed_ms(0)));
          ser.max_tensile_kn.push_back(engine::n_to_kn(std::max(0.0, bin_max)));
          ser.max_compressive_kn.push_back(engine::n_to_kn(std::min(0.0, bin_min)));
          bin_max = bin_min = 0.0;
          while (next_sample <= t_after + 1e-9) next_sample += series_dt;
        }
      }
      if (step % head_every == 0) {
        const double head = run.head_position_m();
        if (std::isnan(sim_t_enter) && prev_head < a_pos && head >= a_pos)
          sim_t_enter = prev_t + (t_after - prev_t) * (a_pos - prev_head) / (head - prev_head);
        if (std::isnan(sim_t_exit) && prev_head < exit_pos && head >= exit_pos)
          sim_t_exit = prev_t + (t_after - prev_t) * (exit_pos - prev_head) / (head - prev_head);
        prev_head = head;
        prev_t = t_after;
      }
    };
    for (const BrakeCalibration& b : cal.brake) {
      run.run_to(b.t_s, on_row, on_step);
      sim.set_brake_efficiency_scale(b.scale);
    }
    run.run_to(span.t1, on_row, on_step);
    if (energy_started) {
      const auto& e1 = sim.energy();
      out.traction_work_kwh = (e1.traction_work_j - e0.traction_work_j) / 3.6e6;
      out.electric_brake_work_kwh = (e1.electric_brake_work_j - e0.electric_brake_work_j) / 3.6e6;
    }
    {
      const auto st = sim.solver_stats();
      out.solver_steps = st.steps;
      out.solver_evaluations = st.evaluations;
      out.solver_not_converged = st.not_converged;
    }
    out.compared_rows = err.rows;
    out.speed_error_mean_kmh = err.mean();
    out.speed_error_max_kmh = err.max;
    out.end_position_error_m =
        run.head_position_m() - frame.to_position_m(tl.km_post_at(span.t1));
    // A simulated train slower than the recorded one has not left the scene at
    // the recorded exit time: run on (still driven by the recorded controls;
    // no rows compared and no forces taken: those belong to the recorded
    // passage) until its head leaves,
    // for at most kExitOverrun_s, so the simulated running time is defined.
    constexpr double kExitOverrun_s = 120.0;
    if (std::isnan(sim_t_exit) && !std::isnan(sim_t_enter)) {
      const double limit = span.t1 + kExitOverrun_s;
      auto no_row = [](std::size_t, double) {};
      // Whole seconds past the recorded exit (run_to stops within a step of
      // its target, so targets are counted, not compared with now()).
      for (int k = 1; k <= static_cast<int>(kExitOverrun_s); ++k) {
        if (!std::isnan(sim_t_exit) || sim.stopped()) break;
        run.run_to(std::min(limit, span.t1 + k), no_row, on_step);
      }
    }
    out.max_tensile = tensile;
    out.max_compressive = compressive;
    out.gear_capacity = gears.report();
    for (engine::ConnectionCapacity& c : out.gear_capacity.connections) {
      c.first_solid_position_m = frame.to_km_post_m(c.first_solid_position_m);
      c.first_over_limit_position_m = frame.to_km_post_m(c.first_over_limit_position_m);
    }
    out.f_cmax_kn = std::max(std::abs(tensile.force_kn), std::abs(compressive.force_kn));
    out.w_t_kwh = out.traction_work_kwh + out.electric_brake_work_kwh;
    if (!std::isnan(sim_t_enter) && !std::isnan(sim_t_exit)) {
      out.sim_running_time_s = sim_t_exit - sim_t_enter;
    }
    out.ok = true;
  } catch (const std::exception& e) {
    out.ok = false;
    out.error = std::string("simulator: ") + e.what();
  }
  out.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

void to_json(nlohmann::json& j, const ReconstructionOptions& o) {
  j = {{"lead_in_s", o.lead_in_s},
       {"lead_in_traction_s", o.lead_in_traction_s},
       {"integrator", o.integrator},
       {"dt_s", o.dt_s},
       {"tolerance_n", o.tolerance_n},
       {"max_iterations", o.max_iterations},
       {"predictor_evaluation", o.predictor_evaluation},
       {"infer_brake_commands", o.infer_brake_commands},
       {"brake_stage_gap_s", o.brake_stage_gap_s},
       {"locotrol_delay_s", o.locotrol_delay_s},
       {"calibrate", o.calibrate},
       {"calibrate_above_kmh", o.calibrate_above_kmh},
       {"coarse_wagons_per_mass", o.coarse_wagons_per_mass},
       {"coarse_dt_s", o.coarse_dt_s},
       {"scale_min", o.scale_min},
       {"scale_max", o.scale_max},
       {"brake_scale_min", o.brake_scale_min},
       {"brake_scale_max", o.brake_scale_max},
       {"free_parameter", o.free_parameter},
       {"min_free_s", o.min_free_s},
       {"skip_transient_s", o.skip_transient_s},
       {"mass_scale_min", o.mass_scale_min},
       {"mass_scale_max", o.mass_scale_max},
       {"series_step_s", o.series_step_s},
       {"coupler_limit_kn", o.coupler_limit_kn}};
}

void to_json(nlohmann::json& j, const BrakeCalibration& b) {
  j = {{"t_s", b.t_s}, {"scale", b.scale}, {"rows", b.rows}};
}

void to_json(nlohmann::json& j, const ReconstructionSeries& s) {
  j = {{"t_s", s.t_s},
       {"km_post_m", s.km_post_m},
       {"speed_kmh", s.speed_kmh},
       {"max_tensile_kn", s.max_tensile_kn},
       {"max_compressive_kn", s.max_compressive_kn}};
}

void to_json(nlohmann::json& j, const ForceProfile& p) {
  if (p.kind.empty()) {
    j = nullptr;
    return;
  }
  j = {{"kind", p.kind},
       {"t_s", p.t_s},
       {"km_post_m", p.km_post_m},
       {"coupler_force_kn", p.coupler_force_kn}};
}

void to_json(nlohmann::json& j, const CouplerPeak& p) {
  j = {{"force_kn", p.force_kn}, {"coupler", p.coupler}, {"t_s", p.t_s},
       {"km_post_m", p.km_post_m}};
}

void to_json(nlohmann::json& j, const SceneReconstruction& r) {
  j = {{"ok", r.ok},
       {"t_start_s", r.t_start_s},
       {"t_end_s", r.t_end_s},
       {"compared_rows", r.compared_rows},
       {"speed_error_mean_kmh", r.speed_error_mean_kmh},
       {"speed_error_max_kmh", r.speed_error_max_kmh},
       {"end_position_error_m", r.end_position_error_m},
       {"max_tensile", r.max_tensile},
       {"max_compressive", r.max_compressive},
       {"f_cmax_kn", r.f_cmax_kn},
       {"traction_work_kwh", r.traction_work_kwh},
       {"electric_brake_work_kwh", r.electric_brake_work_kwh},
       {"w_t_kwh", r.w_t_kwh},
       {"running_time_s", r.running_time_s},
       {"sim_running_time_s", r.sim_running_time_s},
       {"resistance_scale", r.resistance_scale},
       {"mass_scale", r.mass_scale},
       {"calibrated", r.calibrated},
       {"error_before_calibration_kmh", r.error_before_calibration_kmh},
       {"error_after_calibration_kmh", r.error_after_calibration_kmh},
       {"brake_calibration", r.brake_calibration},
       {"calibration_runs", r.calibration_runs},
       {"dt_s", r.dt_s},
       {"solver", {{"steps", r.solver_steps},
                   {"evaluations", r.solver_evaluations},
                   {"not_converged", r.solver_not_converged}}},
       {"wall_s", r.wall_s}};
  nlohmann::json gears = r.gear_capacity;
  for (auto& c : gears["connections"]) {
    c["first_solid_km_post_m"] = c["first_solid_position_m"];
    c["first_over_limit_km_post_m"] = c["first_over_limit_position_m"];
    c.erase("first_solid_position_m");
    c.erase("first_over_limit_position_m");
  }
  j["gear_capacity"] = std::move(gears);
  if (!r.error.empty()) j["error"] = r.error;
}

}  // namespace ltd::analysis
