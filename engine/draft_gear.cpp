// Wagon connection = slack (dead zone) + front gear + rear gear + locked stiffness,
// all in series (ltd-model §2; Cole 2006 §II.B, Fig. 9.7). Tension positive.
#include "engine/draft_gear.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>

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

// One edge curve of the series pair, force vs connection gear stroke y (after
// the slack): y(F) = x_front(F) + x_rear(F) + F/K_lock, exact on the union of
// both gears' force breakpoints; beyond both gears solid the slope is K_lock.
struct EdgePoints {
  std::vector<double> y, f;  // y ascending from 0, f(0) = 0
};

EdgePoints series(const DraftGearType& a, const DraftGearType& b, bool loading, double k_lock) {
  const auto& fa = loading ? a.load_n : a.unload_n;
  const auto& fb = loading ? b.load_n : b.unload_n;
  std::vector<double> grid{0.0};
  grid.insert(grid.end(), fa.begin(), fa.end());
  grid.insert(grid.end(), fb.begin(), fb.end());
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  EdgePoints c;
  for (double force : grid) {
    c.f.push_back(force);
    c.y.push_back(gear_stroke(a.stroke_m, fa, force) + gear_stroke(b.stroke_m, fb, force) +
                  force / k_lock);
  }
  return c;
}

// Both edge curves of a pair on the union of their breakpoints. On segment k
// (y0_k <= y < y0_{k+1}): f_load = fl0 + sl (y − y0), f_unload = fu0 + su (y − y0);
// each slope is the slope of the curve's own segment there, each fl0 / fu0 the
// curve's value at y0 (so the numbers are those of each curve alone, up to
// rounding). The last segment runs on for ever at K_lock. One lookup serves
// both edges and is branch-free: a uniform bucket table over y gives the
// segment at the bucket start, then a fixed number of conditional increments
// (the most breakpoints one bucket holds; buckets are refined until that is 1).
class PairCurves {
 public:
  struct Segment {
    double y0, fl0, sl, fu0, su;
  };
  PairCurves() = default;
  PairCurves(const EdgePoints& load, const EdgePoints& unload, double k_lock) {
    std::vector<double> ys = load.y;
    ys.insert(ys.end(), unload.y.begin(), unload.y.end());
    std::sort(ys.begin(), ys.end());
    ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
    // Value and slope of curve c on the segment starting at y0.
    auto on = [k_lock](const EdgePoints& c, double y0, double* slope) {
      if (y0 >= c.y.back()) {
        *slope = k_lock;
        return c.f.back() + k_lock * (y0 - c.y.back());
      }
      const std::size_t j =
          static_cast<std::size_t>(std::upper_bound(c.y.begin(), c.y.end(), y0) - c.y.begin()) -
          1;
      *slope = (c.f[j + 1] - c.f[j]) / (c.y[j + 1] - c.y[j]);
      return c.f[j] + *slope * (y0 - c.y[j]);
    };
    for (double y0 : ys) {
      Segment s{y0, 0, 0, 0, 0};
      s.fl0 = on(load, y0, &s.sl);
      s.fu0 = on(unload, y0, &s.su);
      seg_.push_back(s);
    }
    seg_.push_back({std::numeric_limits<double>::infinity(), 0, 0, 0, 0});  // sentinel
    y_last_ = ys.back();
    // Buckets b = floor(min(y, y_last)·nb / y_last), 0..nb. A margin of 1e-9 y_last
    // on each side of a bucket covers the rounding of that product.
    const std::size_t n = ys.size();
    for (std::size_t nb = 64;; nb *= 2) {
      const double width = y_last_ / static_cast<double>(nb), margin = 1e-9 * y_last_;
      bucket_.assign(nb + 1, static_cast<std::uint32_t>(n - 1));
      scan_ = 0;
      for (std::size_t b = 0; b < nb; ++b) {
        const double lower = static_cast<double>(b) * width - margin;
        const double upper = static_cast<double>(b + 1) * width + margin;
        std::size_t k = 0;
        while (k + 1 < n && ys[k + 1] <= lower) ++k;
        std::size_t steps = 0;
        while (k + 1 + steps < n && ys[k + 1 + steps] < upper) ++steps;
        bucket_[b] = static_cast<std::uint32_t>(k);
        scan_ = std::max(scan_, steps);
      }
      inv_width_ = static_cast<double>(nb) / y_last_;
      if (scan_ <= 1 || nb >= 4096) break;
    }
  }
  // The segment of stroke y > 0.
  [[gnu::always_inline]] const Segment& at(double y) const {
    const double yc = std::min(y_last_, y);  // NaN → y_last
    std::size_t k = bucket_[static_cast<std::size_t>(yc * inv_width_)];
    for (std::size_t i = 0; i < scan_; ++i) k += y >= seg_[k + 1].y0 ? 1 : 0;
    return seg_[k];
  }

 private:
  std::vector<Segment> seg_;
  std::vector<std::uint32_t> bucket_;
  std::size_t scan_ = 0;
  double y_last_ = 0.0, inv_width_ = 0.0;
};

// Everything precomputed for one (front gear, rear gear, K_lock) combination.
// The §2 parameters of a mixed pair are the mean of the two gears' values.
struct PairModel {
  const DraftGearType* front = nullptr;
  const DraftGearType* rear = nullptr;
  double k_lock = 0.0;
  PairCurves curves;
  double h1, h2, h3, h4, h5, inv_h5, vc, mu_s, mu_k;
  bool has_stick;      // vc > 0 and μs != μk (HM-1): stick = (vc − |dv|)·stick_slope below vc
  double stick_slope;  // (μs − μk) / vc
};

PairModel make_pair(const DraftGearType* front, const DraftGearType* rear, double k_lock) {
  PairModel m;
  m.front = front;
  m.rear = rear;
  m.k_lock = k_lock;
  m.curves = PairCurves(series(*front, *rear, true, k_lock), series(*front, *rear, false, k_lock),
                        k_lock);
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

// Connections of a bound set: drawbars (linear) and gear connections are kept
// in separate index lists, the gear connections grouped by law variant (which
// §2 terms their pair has), so the sweep has no per-connection kind test.
struct BoundDrawbar {
  std::size_t k = 0;
  double stiffness = 0.0, damping = 0.0;
};
struct BoundGear {
  std::size_t k = 0;
  const PairModel* pair = nullptr;
  double half_slack = 0.0;
};

// A set of bound connections evaluated by `Law`: Law::variant(pair) <
// Law::kVariants picks the compile-time specialisation Law::eval<V, Tangents>.
template <class Law>
class BoundSet final : public ConnectionSet {
 public:
  BoundSet(const std::vector<ConnectionParams>& params, Law law) : law_(law), size_(params.size()) {
    for (std::size_t k = 0; k < params.size(); ++k) {
      const ConnectionParams& p = params[k];
      if (p.drawbar) {
        drawbars_.push_back({k, p.locked_stiffness_n_per_m, p.drawbar_damping_n_s_per_m});
      } else {
        const PairModel& pair = pairs_.get(p);
        gears_[Law::variant(pair)].push_back({k, &pair, 0.5 * p.slack_m});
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
    }
    sweep(std::make_index_sequence<Law::kVariants>{}, tangents, mem, u, v, force, stiffness,
          damping);
  }
  std::size_t size() const override { return size_; }

 private:
  template <std::size_t... V>
  void sweep(std::index_sequence<V...>, bool tangents, const ConnectionMemory* mem,
             const double* u, const double* v, double* force, double* stiffness,
             double* damping) const {
    if (tangents) {
      (sweep_variant<V, true>(mem, u, v, force, stiffness, damping), ...);
    } else {
      (sweep_variant<V, false>(mem, u, v, force, stiffness, damping), ...);
    }
  }
  template <std::size_t V, bool Tangents>
  void sweep_variant(const ConnectionMemory* mem, const double* u, const double* v, double* force,
                     double* stiffness, double* damping) const {
    for (const BoundGear& b : gears_[V]) {
      const std::size_t k = b.k;
      const ConnectionForce f = law_.template eval<V, Tangents>(*b.pair, b.half_slack, mem[k],
                                                                u[k] - u[k + 1], v[k] - v[k + 1]);
      force[k] = f.force_n;
      if constexpr (Tangents) {
        stiffness[k] = f.stiffness_n_per_m;
        damping[k] = f.damping_n_s_per_m;
      }
    }
  }

  PairStore pairs_;
  std::vector<BoundDrawbar> drawbars_;
  std::array<std::vector<BoundGear>, Law::kVariants> gears_;
  Law law_;
  std::size_t size_ = 0;
};

// Law::eval<V, true> for the variant of the pair: the one-connection path.
template <std::size_t V = 0, class Law>
ConnectionForce eval_one(const Law& law, const PairModel& m, double half_slack,
                         const ConnectionMemory& mem, double dx, double dv) {
  if constexpr (V + 1 < Law::kVariants) {
    if (Law::variant(m) != V) return eval_one<V + 1>(law, m, half_slack, mem, dx, dv);
  }
  return law.template eval<V, true>(m, half_slack, mem, dx, dv);
}

// ------------------------------------------------------------ hysteresis

// Fancher et al. (1980) transition toward the loading / unloading edge with the
// §2 friction, damping and stick terms, then the locking correction: the
// secant stiffness over the step is capped at K_lock (see docs/engine.md).
// With Tangents, also the exact derivatives dF/d(dx), dF/d(dv) of the branch
// the state is on (the one a small step away from the committed state stays
// on), clamped at >= 0 for the implicit solver.
// Variant bits: 1 steel friction (h3 > 0), 2 elastomer (h1 > 0), 4 stick (HM-1).
struct HysteresisLaw {
  static constexpr std::size_t kVariants = 8;
  static std::size_t variant(const PairModel& m) {
    return (m.h3 > 0.0 ? 1u : 0u) | (m.h1 > 0.0 ? 2u : 0u) | (m.has_stick ? 4u : 0u);
  }
  template <std::size_t V, bool Tangents>
  [[gnu::always_inline]] ConnectionForce eval(const PairModel& m, double half_slack,
                                              const ConnectionMemory& mem, double dx,
                                              double dv) const {
    constexpr bool kSteel = (V & 1) != 0, kElastomer = (V & 2) != 0, kStick = (V & 4) != 0;
    // Gear-pair stroke after the slack and the side (+1 tension, −1 compression).
    const double y = std::abs(dx) - half_slack;
    if (!(y > 0.0)) return {0.0, 0.0, 0.0};  // inside the slack: no contact, exactly zero force
    const double side = std::copysign(1.0, dx);  // dx != 0 here
    // The committed state counts only on the same side and in contact; otherwise
    // the gear starts free (stroke 0, force 0).
    const double y_prev = std::abs(mem.dx_m) - half_slack;
    const bool same = y_prev > 0.0 && std::signbit(mem.dx_m) == std::signbit(dx);
    const double yp = same ? y_prev : 0.0;
    const double fp = same ? std::max(0.0, side * mem.force_n) : 0.0;
    const double speed = std::abs(dv);
    const PairCurves::Segment& seg = m.curves.at(y);
    const double fl = seg.fl0 + seg.sl * (y - seg.y0);
    const double fu = seg.fu0 + seg.su * (y - seg.y0);
    // Loading edge and its derivatives d/dy, d/d(speed).
    double load_edge = fl, load_y = seg.sl, load_s = 0.0;
    double unload_edge = fu, unload_y = seg.su, unload_s = 0.0;
    if constexpr (kStick) {  // HM-1 stick: (vc − |dv|)·(μs − μk)/vc below vc
      const double stick = std::max(0.0, m.vc - speed) * m.stick_slope;
      const double dstick = speed < m.vc ? -m.stick_slope : 0.0;
      load_edge += fl * stick;
      load_y = seg.sl * (1.0 + stick);
      load_s = fl * dstick;
      const double unload_raw = fu - fu * stick;  // friction opposes both ways
      unload_edge = std::max(0.0, unload_raw);
      unload_y = unload_raw > 0.0 ? seg.su * (1.0 - stick) : 0.0;
      unload_s = unload_raw > 0.0 ? -fu * dstick : 0.0;
    }
    if constexpr (kSteel) {
      const double e = m.h3 * fast_exp(y - m.h4 * speed);
      load_edge += e * fl;
      if constexpr (Tangents) {
        load_y += e * (seg.sl + fl);
        load_s -= m.h4 * e * fl;
      }
    }
    if constexpr (kElastomer) {
      const double e = fast_exp(-m.h2 * y);
      load_edge += m.h1 * speed * (1.0 - e);
      if constexpr (Tangents) {
        load_y += m.h1 * speed * m.h2 * e;
        load_s += m.h1 * (1.0 - e);
      }
    }
    // Target edge: the loading edge when loading; when unloading the unloading
    // edge, which never raises the force (min with F_prev). The conditions below
    // flip unpredictably between Newton iterates (loading vs unloading, locked or
    // not), so each is a select of computed values (compiled branch-free).
    const double dy = y - yp;
    const bool loading = dy >= 0.0;
    const double edge = loading ? load_edge : std::min(fp, unload_edge);
    const double w = fast_exp(-std::abs(dy) * m.inv_h5);
    double f = edge + (fp - edge) * w;
    double f_y = 0.0, f_s = 0.0;
    if constexpr (Tangents) {
      const double edge_y = loading ? load_y : (unload_edge < fp ? unload_y : 0.0);
      const double edge_s = loading ? load_s : (unload_edge < fp ? unload_s : 0.0);
      const double lag_y = (fp - edge) * w * m.inv_h5;
      f_y = edge_y * (1.0 - w) - (loading ? lag_y : -lag_y);
      f_s = edge_s * (1.0 - w);
    }
    // Locking correction: (f − fp) / dy > K_lock, i.e. dy·(f − fp − K_lock·dy) > 0.
    // (Often active at small steps, where the Fancher slope (edge − fp)/h5
    // exceeds K_lock.)
    const double locked = m.k_lock * dy;
    const bool lock = dy * ((f - fp) - locked) > 0.0;
    f = lock ? fp + locked : f;
    if constexpr (Tangents) {
      f_y = lock ? m.k_lock : f_y;
      f_s = lock ? 0.0 : f_s;
    }
    // The lagged force stays inside the band [unloading edge, loading edge]: where
    // the two edges meet (below the preloads, both are K_lock·y) a lag on either
    // side would make the loop run backwards and create energy.
    const double lower = loading ? unload_edge : 0.0;
    const double upper = loading ? std::numeric_limits<double>::infinity() : load_edge;
    const bool up = f < lower, down = f > upper;
    f = std::min(std::max(f, lower), upper);
    if constexpr (Tangents) {
      f_y = up ? unload_y : (down ? load_y : f_y);
      f_s = up ? unload_s : (down ? load_s : f_s);
    }
    if (f <= 0.0) return {0.0, 0.0, 0.0};
    // F = side·f(y, |dv|), y = side·dx − slack/2: dF/d(dx) = f_y, dF/d(dv) = side·sign(dv)·f_s
    // (sign(±0) = +1: −0 + 0 is +0).
    const double sv = std::copysign(1.0, dv + 0.0);
    const double c = side * sv * f_s;
    return {side * f, f_y > 0.0 ? f_y : 0.0, c > 0.0 ? c : 0.0};
  }
};

class HysteresisModel final : public ConnectionModel {
 public:
  ConnectionForce evaluate(const ConnectionParams& p, const ConnectionMemory& committed, double dx,
                           double dv) const override {
    if (p.drawbar) return drawbar_force(p, dx, dv);
    return eval_one(HysteresisLaw{}, cache_.get(p), 0.5 * p.slack_m, committed, dx, dv);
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
  static constexpr std::size_t kVariants = 1;
  static std::size_t variant(const PairModel&) { return 0; }
  template <std::size_t, bool>
  ConnectionForce eval(const PairModel& m, double half_slack, const ConnectionMemory&, double dx,
                       double dv) const {
    const double side = dx >= 0.0 ? 1.0 : -1.0;
    const double y = std::max(0.0, std::abs(dx) - half_slack);
    if (y <= 0.0) return {0.0, 0.0, 0.0};
    const PairCurves::Segment& seg = m.curves.at(y);
    const double sl = seg.sl, su = seg.su;
    const double fl = seg.fl0 + sl * (y - seg.y0), fu = seg.fu0 + su * (y - seg.y0);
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
    return eval_one(LookupLaw{v_eps_}, cache_.get(p), 0.5 * p.slack_m, mem, dx, dv);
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
