#pragma once
// Beyond the draft gear's capacity (issue: "say so"): per run, which
// connections went solid (slack taken up, both gears at full stroke, the
// locked stiffness carrying the rest), for how long, and where a coupler force
// exceeded the coupler strength limit. A run with such a passage has left the
// range where the model's forces mean anything physical (a real train would
// have broken or buckled there); the report makes that a fact of the result,
// not a large number.
#include <cstddef>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace ltd::engine {

class Simulator;

struct GearCapacityLimits {
  // Coupler force limit, tension and compression: 2,250 kN, TB/T 1335-1996
  // (ltd-model §7 "Safety limits"). Applied to 13A, 13, 16/17 alike: the data
  // hold no breaking loads per coupler type, so none is invented.
  double coupler_limit_n = 2.25e6;
  std::string coupler_limit_source = "TB/T 1335-1996 (ltd-model §7): 2,250 kN";
  // Shorter solid / over-limit contacts are not reported (one step of noise).
  double min_duration_s = 0.0;
};

struct ConnectionCapacity {
  std::size_t coupler = 0;  // 1-based: joins vehicles k and k+1 from the head
  double solid_s = 0.0;     // total time solid
  double first_solid_t_s = -1.0, first_solid_position_m = 0.0;
  double over_limit_s = 0.0;  // total time with |force| > coupler limit
  double first_over_limit_t_s = -1.0, first_over_limit_position_m = 0.0;
  double peak_force_n = 0.0;       // signed, largest |force| of the run, tension positive
  double full_stroke_force_n = 0.0;  // the gear pair's force at full stroke (gear data)
};

struct GearCapacityReport {
  double coupler_limit_n = 0.0;
  std::string coupler_limit_source;
  std::vector<ConnectionCapacity> connections;  // only those solid or over the limit
  std::size_t solid_connections() const;
  std::size_t over_limit_connections() const;
  bool exceeded() const { return !connections.empty(); }  // a failure, not a number
  double solid_s_max() const;
};
void to_json(nlohmann::json& j, const GearCapacityReport& r);

// Watches a simulator step by step: observe() after every step with the step
// length and the time to report (the simulator's, or a trip time). Positions
// are the simulator's line positions of the rear vehicle's centre.
// O(connections) per call, no allocation.
class GearCapacityMonitor {
 public:
  explicit GearCapacityMonitor(const Simulator& sim, GearCapacityLimits limits = {});
  void observe(const Simulator& sim, double dt_s, double t_s);
  GearCapacityReport report() const;

 private:
  GearCapacityLimits limits_;
  std::vector<ConnectionCapacity> all_;
};

}  // namespace ltd::engine
