// Wagon connection = slack (dead zone) + front gear + rear gear + locked stiffness,
// all in series (ltd-model §2; Cole 2006 §II.B, Fig. 9.7). Tension positive.
#include "engine/draft_gear.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "embedded.h"
#include "engine/fast_exp.h"
#include "engine/units.h"

namespace ltd::engine {
namespace {

using nlohmann::json;

// ---------------------------------------------------------------- data file

const json& value_of(const json& j) { return j.is_object() ? j.at("value") : j; }

double num(const json& j, const char* key, double fallback) {
  auto it = j.find(key);
  return it == j.end() ? fallback : value_of(*it).get<double>();
}

void check_curve(const DraftGearType& g) {
  auto bad = [&](const std::string& what) {
    throw std::invalid_argument("draft gear " + g.id + ": " + what);
  };
  const std::size_t n = g.stroke_m.size();
  if (n < 2 || g.load_n.size() != n || g.unload_n.size() != n)
    bad("curves need >= 2 equal-size points");
  if (g.stroke_m[0] != 0.0) bad("stroke must start at 0");
  for (std::size_t k = 1; k < n; ++k) {
    if (!(g.stroke_m[k] > g.stroke_m[k - 1])) bad("stroke not strictly ascending");
    if (!(g.load_n[k] > g.load_n[k - 1])) bad("loading curve not strictly increasing");
    if (!(g.unload_n[k] > g.unload_n[k - 1])) bad("unloading curve not strictly increasing");
  }
  for (std::size_t k = 0; k < n; ++k)
    if (g.unload_n[k] < 0.0 || g.unload_n[k] > g.load_n[k]) bad("need 0 <= unload <= load");
  if (!(g.h5 > 0.0)) bad("h5 must be > 0");
}

std::map<std::string, DraftGearType, std::less<>> load_builtin() {
  std::map<std::string, DraftGearType, std::less<>> out;
  for (std::string_view path : ltd::embedded::list("data/draft_gears/")) {
    if (path.size() < 5 || path.substr(path.size() - 5) != ".json") continue;
    auto text = ltd::embedded::find(path);
    if (!text) continue;
    DraftGearType g = DraftGearType::from_json(json::parse(text->begin(), text->end()));
    std::string id = g.id;
    out.emplace(std::move(id), std::move(g));
  }
  return out;
}

// ------------------------------------------------------- piecewise-linear

// y(x) on ascending xs, linear beyond the last point with slope `tail`, clamped at the first.
// (Used to build the curves; the hot path uses EdgeCurve::at.)
double lerp(const std::vector<double>& xs, const std::vector<double>& ys, double x, double tail,
            double* slope) {
  if (x >= xs.back()) {
    if (slope) *slope = tail;
    return ys.back() + tail * (x - xs.back());
  }
  if (x <= xs.front()) {
    if (slope) *slope = (ys[1] - ys[0]) / (xs[1] - xs[0]);
    return ys.front();
  }
  const std::size_t k =
      static_cast<std::size_t>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin());
  const double s = (ys[k] - ys[k - 1]) / (xs[k] - xs[k - 1]);
  if (slope) *slope = s;
  return ys[k - 1] + s * (x - xs[k - 1]);
}

// Stroke of one gear at force F on one of its curves: 0 up to the first force
// (preload), the inverse of the curve, max stroke once solid.
double gear_stroke(const std::vector<double>& stroke, const std::vector<double>& force, double f) {
  if (f <= force.front()) return 0.0;
  if (f >= force.back()) return stroke.back();
  return lerp(force, stroke, f, 0.0, nullptr);
}

// Force vs connection gear stroke y (after the slack) of one edge curve of the
// series pair: y(F) = x_front(F) + x_rear(F) + F/K_lock, exact on the union of
// both gears' force breakpoints; beyond both gears solid the slope is K_lock.
// Evaluation is O(1): a uniform bucket table over y gives the segment at the
// bucket start, and a short forward scan the segment of y (same numbers as a
// binary search: each segment's slope is precomputed by the same formula).
class EdgeCurve {
 public:
  EdgeCurve() = default;
  EdgeCurve(std::vector<double> y, std::vector<double> f, double k_lock)
      : y_(std::move(y)), f_(std::move(f)), k_lock_(k_lock) {
    const std::size_t n = y_.size();
    slope_.resize(n - 1);
    for (std::size_t k = 1; k < n; ++k) slope_[k - 1] = (f_[k] - f_[k - 1]) / (y_[k] - y_[k - 1]);
    inv_width_ = static_cast<double>(kBuckets) / y_.back();
    bucket_.resize(kBuckets);
    std::size_t seg = 0;
    for (std::size_t b = 0; b < kBuckets; ++b) {
      const double y0 = static_cast<double>(b) / inv_width_;
      while (seg + 2 < n && y_[seg + 1] <= y0) ++seg;
      bucket_[b] = static_cast<std::uint32_t>(seg);
    }
  }
  // f(y) and df/dy; y > 0.
  [[gnu::always_inline]] double at(double y, double* slope) const {
    if (y >= y_.back()) {
      *slope = k_lock_;
      return f_.back() + k_lock_ * (y - y_.back());
    }
    if (y <= 0.0) {
      *slope = slope_[0];
      return f_.front();
    }
    std::size_t b = static_cast<std::size_t>(y * inv_width_);
    if (b >= kBuckets) b = kBuckets - 1;
    std::size_t k = bucket_[b];
    while (y_[k + 1] <= y) ++k;  // y < y_.back(): stops at the last segment
    *slope = slope_[k];
    return f_[k] + slope_[k] * (y - y_[k]);
  }

 private:
  static constexpr std::size_t kBuckets = 64;
  std::vector<double> y_, f_, slope_;
  std::vector<std::uint32_t> bucket_;
  double k_lock_ = 0.0, inv_width_ = 0.0;
};

EdgeCurve series(const DraftGearType& a, const DraftGearType& b, bool loading, double k_lock) {
  const auto& fa = loading ? a.load_n : a.unload_n;
  const auto& fb = loading ? b.load_n : b.unload_n;
  std::vector<double> grid{0.0};
  grid.insert(grid.end(), fa.begin(), fa.end());
  grid.insert(grid.end(), fb.begin(), fb.end());
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  std::vector<double> y, f;
  for (double force : grid) {
    f.push_back(force);
    y.push_back(gear_stroke(a.stroke_m, fa, force) + gear_stroke(b.stroke_m, fb, force) +
                force / k_lock);
  }
  return EdgeCurve(std::move(y), std::move(f), k_lock);
}

// Everything precomputed for one (front gear, rear gear, K_lock) combination.
// The §2 parameters of a mixed pair are the mean of the two gears' values.
struct PairModel {
  const DraftGearType* front = nullptr;
  const DraftGearType* rear = nullptr;
  double k_lock = 0.0;
  EdgeCurve load, unload;
  double h1, h2, h3, h4, h5, inv_h5, vc, mu_s, mu_k;
  bool has_stick;      // vc > 0 and μs != μk (HM-1): stick = (vc − |dv|)·stick_slope below vc
  double stick_slope;  // (μs − μk) / vc
};

PairModel make_pair(const DraftGearType* front, const DraftGearType* rear, double k_lock) {
  PairModel m;
  m.front = front;
  m.rear = rear;
  m.k_lock = k_lock;
  m.load = series(*front, *rear, true, k_lock);
  m.unload = series(*front, *rear, false, k_lock);
  auto mean = [&](double DraftGearType::*f) { return 0.5 * (front->*f + rear->*f); };
  m.h1 = mean(&DraftGearType::h1);
  m.h2 = mean(&DraftGearType::h2);
  m.h3 = mean(&DraftGearType::h3);
  m.h4 = mean(&DraftGearType::h4);
  m.h5 = mean(&DraftGearType::h5);
  m.inv_h5 = 1.0 / m.h5;
  m.vc = mean(&DraftGearType::vc);
  m.mu_s = mean(&DraftGearType::mu_s);
  m.mu_k = mean(&DraftGearType::mu_k);
  m.has_stick = m.vc > 0.0 && m.mu_s != m.mu_k;
  m.stick_slope = m.has_stick ? (m.mu_s - m.mu_k) / m.vc : 0.0;
  return m;
}

// Pair models, deduplicated by (front, rear, K_lock). The gear types must
// outlive the pairs (as ConnectionParams already requires).
class PairStore {
 public:
  const PairModel& get(const ConnectionParams& p) {
    const DraftGearType* f = p.front_gear ? p.front_gear : p.rear_gear;
    const DraftGearType* r = p.rear_gear ? p.rear_gear : p.front_gear;
    if (!f) throw std::invalid_argument("connection: no draft gear given");
    if (!(p.locked_stiffness_n_per_m > 0.0))
      throw std::invalid_argument("connection: locked stiffness must be > 0");
    for (const auto& m : models_)
      if (m->front == f && m->rear == r && m->k_lock == p.locked_stiffness_n_per_m) return *m;
    models_.push_back(std::make_unique<PairModel>(make_pair(f, r, p.locked_stiffness_n_per_m)));
    return *models_.back();
  }

 private:
  std::vector<std::unique_ptr<PairModel>> models_;
};

// Thread-safe store for the one-connection evaluate() path (tests, tools).
class PairCache {
 public:
  const PairModel& get(const ConnectionParams& p) const {
    std::lock_guard<std::mutex> lock(mu_);
    return store_.get(p);
  }

 private:
  mutable std::mutex mu_;
  mutable PairStore store_;
};

// Drawbar inside a unit: no slack, no gear; locked stiffness + light damper
// (Cole §II.B.2–3: "a linear damper of very small value").
ConnectionForce drawbar_force(const ConnectionParams& p, double dx, double dv) {
  const double k = p.locked_stiffness_n_per_m, c = p.drawbar_damping_n_s_per_m;
  return {k * dx + c * dv, k, c};
}

// Gear-pair stroke after the slack (>= 0) and the side (+1 tension, −1 compression).
double gear_stroke_of(double dx, double half_slack, double* side) {
  *side = dx >= 0.0 ? 1.0 : -1.0;
  return std::max(0.0, std::abs(dx) - half_slack);
}

// Connections of a bound set: drawbars (linear) and gear connections are kept
// in two index lists, so the sweep has no per-connection kind test.
struct BoundDrawbar {
  std::size_t k = 0;
  double stiffness = 0.0, damping = 0.0;
};
struct BoundGear {
  std::size_t k = 0;
  const PairModel* pair = nullptr;
  double half_slack = 0.0;
};

// A set of bound connections evaluated by `Law` (a static force function).
template <class Law>
class BoundSet final : public ConnectionSet {
 public:
  BoundSet(const std::vector<ConnectionParams>& params, Law law) : law_(law), size_(params.size()) {
    for (std::size_t k = 0; k < params.size(); ++k) {
      const ConnectionParams& p = params[k];
      if (p.drawbar) {
        drawbars_.push_back({k, p.locked_stiffness_n_per_m, p.drawbar_damping_n_s_per_m});
      } else {
        gears_.push_back({k, &pairs_.get(p), 0.5 * p.slack_m});
      }
    }
  }
  void evaluate(const ConnectionMemory* mem, const double* u, const double* v, bool tangents,
                double* force, double* stiffness, double* damping) const override {
    for (const BoundDrawbar& b : drawbars_) {
      const std::size_t k = b.k;
      force[k] = b.stiffness * (u[k] - u[k + 1]) + b.damping * (v[k] - v[k + 1]);
    }
    if (tangents) {
      for (const BoundDrawbar& b : drawbars_) {
        stiffness[b.k] = b.stiffness;
        damping[b.k] = b.damping;
      }
      for (const BoundGear& b : gears_) {
        const std::size_t k = b.k;
        const ConnectionForce f = law_.template eval<true>(*b.pair, b.half_slack, mem[k],
                                                           u[k] - u[k + 1], v[k] - v[k + 1]);
        force[k] = f.force_n;
        stiffness[k] = f.stiffness_n_per_m;
        damping[k] = f.damping_n_s_per_m;
      }
    } else {
      for (const BoundGear& b : gears_) {
        const std::size_t k = b.k;
        force[k] = law_.template eval<false>(*b.pair, b.half_slack, mem[k], u[k] - u[k + 1],
                                             v[k] - v[k + 1])
                       .force_n;
      }
    }
  }
  std::size_t size() const override { return size_; }

 private:
  PairStore pairs_;
  std::vector<BoundDrawbar> drawbars_;
  std::vector<BoundGear> gears_;
  Law law_;
  std::size_t size_ = 0;
};

// ------------------------------------------------------------ hysteresis

// Fancher et al. (1980) transition toward the loading / unloading edge with the
// §2 friction, damping and stick terms, then the locking correction: the
// secant stiffness over the step is capped at K_lock (see docs/engine.md).
// With Tangents, also the exact derivatives dF/d(dx), dF/d(dv) of the branch
// the state is on (the one a small step away from the committed state stays
// on), clamped at >= 0 for the implicit solver.
struct HysteresisLaw {
  template <bool Tangents>
  [[gnu::always_inline]] ConnectionForce eval(const PairModel& m, double half_slack,
                                              const ConnectionMemory& mem, double dx,
                                              double dv) const {
    double side, side_prev;
    const double y = gear_stroke_of(dx, half_slack, &side);
    if (y <= 0.0) return {0.0, 0.0, 0.0};  // inside the slack: no contact, exactly zero force
    const double y_prev_raw = gear_stroke_of(mem.dx_m, half_slack, &side_prev);
    // The committed state counts only on the same side and in contact; otherwise
    // the gear starts free (stroke 0, force 0).
    const bool same = side_prev == side && y_prev_raw > 0.0;
    const double yp = same ? y_prev_raw : 0.0;
    const double fp = same ? std::max(0.0, side * mem.force_n) : 0.0;
    const double speed = std::abs(dv);
    double stick = 0.0, dstick = 0.0;  // HM-1 stick and d(stick)/d(speed)
    if (m.has_stick && speed < m.vc) {
      stick = (m.vc - speed) * m.stick_slope;
      dstick = -m.stick_slope;
    }
    double sl, su;
    const double fl = m.load.at(y, &sl);
    double load_edge = fl + fl * stick;
    double load_y = sl * (1.0 + stick), load_s = fl * dstick;  // d/dy, d/d(speed)
    if (m.h3 > 0.0) {                                          // steel friction
      const double e = m.h3 * fast_exp(y - m.h4 * speed);
      load_edge += e * fl;
      if constexpr (Tangents) {
        load_y += e * (sl + fl);
        load_s -= m.h4 * e * fl;
      }
    }
    if (m.h1 > 0.0) {  // elastomer
      const double e = fast_exp(-m.h2 * y);
      load_edge += m.h1 * speed * (1.0 - e);
      if constexpr (Tangents) {
        load_y += m.h1 * speed * m.h2 * e;
        load_s += m.h1 * (1.0 - e);
      }
    }
    const double fu = m.unload.at(y, &su);
    const double unload_raw = fu - fu * stick;  // friction opposes both ways
    const double unload_edge = std::max(0.0, unload_raw);
    const double unload_y = unload_raw > 0.0 ? su * (1.0 - stick) : 0.0;
    const double unload_s = unload_raw > 0.0 ? -fu * dstick : 0.0;
    const bool loading = y >= yp;
    // Unloading never raises the force.
    double edge, edge_y, edge_s;
    if (loading) {
      edge = load_edge, edge_y = load_y, edge_s = load_s;
    } else if (unload_edge < fp) {
      edge = unload_edge, edge_y = unload_y, edge_s = unload_s;
    } else {
      edge = fp, edge_y = 0.0, edge_s = 0.0;
    }
    const double dy = y - yp;
    const double w = fast_exp(-std::abs(dy) * m.inv_h5);
    double f = edge + (fp - edge) * w;
    double f_y = 0.0, f_s = 0.0;
    if constexpr (Tangents) {
      f_y = edge_y * (1.0 - w) - (fp - edge) * w * m.inv_h5 * (loading ? 1.0 : -1.0);
      f_s = edge_s * (1.0 - w);
    }
    // Locking correction: (f − fp) / dy > K_lock, written without the division.
    if ((dy > 0.0 && f - fp > m.k_lock * dy) || (dy < 0.0 && f - fp < m.k_lock * dy)) {
      f = fp + m.k_lock * dy;
      f_y = m.k_lock, f_s = 0.0;
    }
    // The lagged force stays inside the band [unloading edge, loading edge]: where
    // the two edges meet (below the preloads, both are K_lock·y) a lag on either
    // side would make the loop run backwards and create energy.
    if (loading) {
      if (unload_edge > f) f = unload_edge, f_y = unload_y, f_s = unload_s;
    } else if (load_edge < f) {
      f = load_edge, f_y = load_y, f_s = load_s;
    }
    if (f <= 0.0) return {0.0, 0.0, 0.0};
    // F = side·f(y, |dv|), y = side·dx − slack/2: dF/d(dx) = f_y, dF/d(dv) = side·sign(dv)·f_s.
    const double sv = dv >= 0.0 ? 1.0 : -1.0;
    return {side * f, std::max(0.0, f_y), std::max(0.0, side * sv * f_s)};
  }
};

class HysteresisModel final : public ConnectionModel {
 public:
  ConnectionForce evaluate(const ConnectionParams& p, const ConnectionMemory& committed, double dx,
                           double dv) const override {
    if (p.drawbar) return drawbar_force(p, dx, dv);
    return HysteresisLaw{}.eval<true>(cache_.get(p), 0.5 * p.slack_m, committed, dx, dv);
  }
  std::string name() const override { return "hysteresis"; }
  std::shared_ptr<const ConnectionSet> bind(std::vector<ConnectionParams> params) const override {
    return std::make_shared<BoundSet<HysteresisLaw>>(params, HysteresisLaw{});
  }

 private:
  PairCache cache_;
};

// ---------------------------------------------------------------- lookup

struct LookupLaw {
  double v_eps = 1e-3;
  template <bool Tangents>
  ConnectionForce eval(const PairModel& m, double half_slack, const ConnectionMemory&, double dx,
                       double dv) const {
    double side;
    const double y = gear_stroke_of(dx, half_slack, &side);
    if (y <= 0.0) return {0.0, 0.0, 0.0};
    double sl, su;
    const double fl = m.load.at(y, &sl), fu = m.unload.at(y, &su);
    const double cm = 0.5 * (fl + fu), ca = 0.5 * (fl - fu);    // magnitudes
    const double kcm = 0.5 * (sl + su), kca = 0.5 * (sl - su);  // d/dy
    if (std::abs(dv) >= v_eps) {
      const double s = dx * dv > 0.0 ? 1.0 : -1.0;  // sign(Δx·Δv): +1 loading
      return {side * (cm + ca * s), std::max(0.0, kcm + kca * s), 0.0};
    }
    // F = F_CM(Δx) + |F_CA(Δx)|·Δv/v_eps, F_CM odd in Δx.
    return {side * cm + ca * dv / v_eps, std::max(0.0, kcm + kca * side * dv / v_eps), ca / v_eps};
  }
};

class LookupModel final : public ConnectionModel {
 public:
  explicit LookupModel(double v_eps) : v_eps_(v_eps) {}
  ConnectionForce evaluate(const ConnectionParams& p, const ConnectionMemory& mem, double dx,
                           double dv) const override {
    if (p.drawbar) return drawbar_force(p, dx, dv);
    return LookupLaw{v_eps_}.eval<true>(cache_.get(p), 0.5 * p.slack_m, mem, dx, dv);
  }
  std::string name() const override { return "lookup"; }
  std::shared_ptr<const ConnectionSet> bind(std::vector<ConnectionParams> params) const override {
    return std::make_shared<BoundSet<LookupLaw>>(params, LookupLaw{v_eps_});
  }

 private:
  double v_eps_;
  PairCache cache_;
};

// Default binding: one virtual evaluate() per connection.
class GenericSet final : public ConnectionSet {
 public:
  GenericSet(const ConnectionModel& model, std::vector<ConnectionParams> params)
      : model_(model), params_(std::move(params)) {}
  void evaluate(const ConnectionMemory* mem, const double* u, const double* v, bool tangents,
                double* force, double* stiffness, double* damping) const override {
    for (std::size_t k = 0; k < params_.size(); ++k) {
      const ConnectionForce f =
          model_.evaluate(params_[k], mem[k], u[k] - u[k + 1], v[k] - v[k + 1]);
      force[k] = f.force_n;
      if (tangents) {
        stiffness[k] = f.stiffness_n_per_m;
        damping[k] = f.damping_n_s_per_m;
      }
    }
  }
  std::size_t size() const override { return params_.size(); }

 private:
  const ConnectionModel& model_;
  std::vector<ConnectionParams> params_;
};

}  // namespace

DraftGearType DraftGearType::from_json(const nlohmann::json& j) {
  DraftGearType g;
  g.id = j.at("id").get<std::string>();
  g.family = j.value("family", std::string());
  const json& c = j.at("curve");
  for (double x : c.at("stroke_mm")) g.stroke_m.push_back(x * 1e-3);
  for (double f : c.at("load_kn")) g.load_n.push_back(kn_to_n(f));
  for (double f : c.at("unload_kn")) g.unload_n.push_back(kn_to_n(f));
  g.preload_n = kn_to_n(num(j, "preload_kn", g.load_n.empty() ? 0.0 : n_to_kn(g.load_n[0])));
  g.max_stroke_m =
      num(j, "max_stroke_mm", g.stroke_m.empty() ? 0.0 : g.stroke_m.back() * 1e3) * 1e-3;
  g.capacity_j = num(j, "capacity_kj", 0.0) * 1e3;
  g.h1 = num(j, "h1_n_s_per_m", 0.0);
  g.h2 = num(j, "h2_per_m", 0.0);
  g.h3 = num(j, "h3", 0.0);
  g.h4 = num(j, "h4_s_per_m", 0.0);
  g.h5 = num(j, "h5_mm", g.h5 * 1e3) * 1e-3;
  g.ve = num(j, "ve_ms", g.ve);
  g.vc = num(j, "vc_ms", g.vc);
  g.mu_s = num(j, "mu_s", 0.0);
  g.mu_k = num(j, "mu_k", 0.0);
  check_curve(g);
  if (std::abs(g.max_stroke_m - g.stroke_m.back()) > 1e-9)
    throw std::invalid_argument("draft gear " + g.id + ": max stroke != last curve point");
  return g;
}

const DraftGearType& DraftGearType::builtin(const std::string& id) {
  static const auto gears = load_builtin();
  auto it = gears.find(id);
  if (it == gears.end()) throw std::out_of_range("unknown draft gear type " + id);
  return it->second;
}

std::shared_ptr<const ConnectionSet> ConnectionModel::bind(
    std::vector<ConnectionParams> params) const {
  return std::make_shared<GenericSet>(*this, std::move(params));
}

std::unique_ptr<ConnectionModel> make_hysteresis_model() {
  return std::make_unique<HysteresisModel>();
}

std::unique_ptr<ConnectionModel> make_lookup_model(double v_eps_ms) {
  return std::make_unique<LookupModel>(v_eps_ms);
}

std::unique_ptr<ConnectionModel> make_connection_model(const std::string& name) {
  if (name == "hysteresis") return make_hysteresis_model();
  if (name == "lookup") return make_lookup_model();
  throw std::invalid_argument("unknown connection model \"" + name + "\"");
}

}  // namespace ltd::engine
