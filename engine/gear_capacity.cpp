// Gear capacity report (see gear_capacity.h).
#include "engine/gear_capacity.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "engine/simulator.h"
#include "engine/units.h"

namespace ltd::engine {

GearCapacityMonitor::GearCapacityMonitor(const Simulator& sim, GearCapacityLimits limits)
    : limits_(std::move(limits)) {
  const auto full = sim.gear_full_stroke_force_n();
  all_.resize(full.size());
  for (std::size_t k = 0; k < all_.size(); ++k) {
    all_[k].coupler = k + 1;
    all_[k].full_stroke_force_n = full[k];
  }
}

void GearCapacityMonitor::observe(const Simulator& sim, double dt_s, double t) {
  const auto force = sim.coupler_force_n();
  const auto solid = sim.gear_solid_dx_m();
  const double limit = limits_.coupler_limit_n;
  for (std::size_t k = 0; k < all_.size(); ++k) {
    ConnectionCapacity& c = all_[k];
    const double f = force[k];
    if (std::abs(f) > std::abs(c.peak_force_n)) c.peak_force_n = f;
    if (std::abs(sim.coupler_dx_m(k)) >= solid[k]) {
      if (c.first_solid_t_s < 0.0) {
        c.first_solid_t_s = t;
        c.first_solid_position_m = sim.vehicle_position_m(k + 1);
      }
      c.solid_s += dt_s;
    }
    if (std::abs(f) > limit) {
      if (c.first_over_limit_t_s < 0.0) {
        c.first_over_limit_t_s = t;
        c.first_over_limit_position_m = sim.vehicle_position_m(k + 1);
      }
      c.over_limit_s += dt_s;
    }
  }
}

GearCapacityReport GearCapacityMonitor::report() const {
  GearCapacityReport r;
  r.coupler_limit_n = limits_.coupler_limit_n;
  r.coupler_limit_source = limits_.coupler_limit_source;
  const double min_s = limits_.min_duration_s;
  for (const ConnectionCapacity& c : all_) {
    const bool solid = c.first_solid_t_s >= 0.0 && c.solid_s > min_s;
    const bool over = c.first_over_limit_t_s >= 0.0 && c.over_limit_s > min_s;
    if (solid || over) r.connections.push_back(c);
  }
  return r;
}

std::size_t GearCapacityReport::solid_connections() const {
  return static_cast<std::size_t>(std::count_if(connections.begin(), connections.end(),
                                                [](const auto& c) { return c.solid_s > 0.0; }));
}
std::size_t GearCapacityReport::over_limit_connections() const {
  return static_cast<std::size_t>(std::count_if(
      connections.begin(), connections.end(), [](const auto& c) { return c.over_limit_s > 0.0; }));
}
double GearCapacityReport::solid_s_max() const {
  double m = 0.0;
  for (const auto& c : connections) m = std::max(m, c.solid_s);
  return m;
}

void to_json(nlohmann::json& j, const GearCapacityReport& r) {
  auto opt = [](double t) { return t >= 0.0 ? nlohmann::json(t) : nlohmann::json(nullptr); };
  nlohmann::json list = nlohmann::json::array();
  for (const ConnectionCapacity& c : r.connections)
    list.push_back({{"coupler", c.coupler},
                    {"solid_s", c.solid_s},
                    {"first_solid_t_s", opt(c.first_solid_t_s)},
                    {"first_solid_position_m",
                     c.first_solid_t_s >= 0.0 ? nlohmann::json(c.first_solid_position_m) : nullptr},
                    {"over_limit_s", c.over_limit_s},
                    {"first_over_limit_t_s", opt(c.first_over_limit_t_s)},
                    {"first_over_limit_position_m",
                     c.first_over_limit_t_s >= 0.0 ? nlohmann::json(c.first_over_limit_position_m)
                                                   : nullptr},
                    {"peak_force_kN", n_to_kn(c.peak_force_n)},
                    {"full_stroke_force_kN", n_to_kn(c.full_stroke_force_n)}});
  j = {{"exceeded", r.exceeded()},
       {"coupler_limit_kN", n_to_kn(r.coupler_limit_n)},
       {"coupler_limit_source", r.coupler_limit_source},
       {"solid_connections", r.solid_connections()},
       {"over_limit_connections", r.over_limit_connections()},
       {"solid_s_max", r.solid_s_max()},
       {"connections", std::move(list)}};
}

}  // namespace ltd::engine
