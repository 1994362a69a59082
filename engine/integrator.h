#pragma once
// Time integrators of the multi-mass train (ltd-model §6) behind one interface:
// Newmark-β with Zhai's explicit predictor and per-step Newton equilibrium
// iteration, and classic explicit fourth-order Runge–Kutta.
//
// The integrator sees the train as a chain of masses (struct of arrays):
//
//   m_i a_i = F_c(i-1) - F_c(i) + drive_i + friction_i            (ltd-model §1)
//
// drive_i  = grade force + traction (N, forward positive), constant over a step;
// friction = resistance + brakes, a set-valued law of capacity cap_i >= 0:
//   moving (v_i != 0):  friction_i = -sign(v_i) cap_i
//   at rest (v_i == 0): friction_i = -F_other,i          if |F_other,i| <= cap_i
//                                    -sign(F_other,i) cap_i  otherwise
// with F_other = every other force. Friction never drives a stopped vehicle; a
// vehicle whose speed would change sign within a step is stopped (v = 0
// exactly) at the end of the step. "At rest" means v_i == 0.0 exactly: the
// integrators write an exact zero when they stop a vehicle.
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace ltd::engine {

struct SimOptions;

// State and loads the integrator advances; the simulator owns one and
// implements the connection force evaluation.
class ChainSystem {
 public:
  virtual ~ChainSystem() = default;

  // Connection forces at a trial state (u, v: displacement from the initial
  // configuration and speed of every vehicle) evaluated with the memory
  // committed at the end of the previous step. Writes conn_force_n (and, when
  // `tangents`, conn_stiffness / conn_damping).
  virtual void evaluate_connections(const double* u, const double* v, bool tangents) = 0;

  void resize(std::size_t vehicles);
  std::size_t size() const { return mass_kg.size(); }

  // Static.
  std::vector<double> mass_kg, inv_mass;
  // Committed state (start of the step on entry to step(), end on return).
  std::vector<double> u_m, v_ms, a_ms2, a_prev_ms2;
  // Loads of the current step, set by the simulator before step().
  std::vector<double> drive_n, friction_cap_n;
  // Output of the last evaluate_connections (size n-1; tension positive).
  std::vector<double> conn_force_n, conn_stiffness, conn_damping;
  // Friction applied at the end of the step (N, signed), for the energy ledger.
  std::vector<double> friction_n;
};

// Solver counters, cumulative over the run.
struct IntegratorStats {
  long long steps = 0;
  long long evaluations = 0;     // connection sweeps
  long long iterations = 0;      // Newton solves (Newmark)
  long long not_converged = 0;   // steps that hit max_iterations (Newmark)
  double max_residual_n = 0.0;   // largest final unbalanced force of a step (Newmark)
  long long rest_steps = 0;      // steps of a held train at rest, taken without a sweep
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual std::string name() const = 0;
  // Advance sys by dt: on return u, v, a are the end-of-step state,
  // conn_force_n the forces at that state and friction_n the applied friction.
  // No allocation (scratch sized at construction).
  virtual void step(ChainSystem& sys, double dt_s) = 0;
  // Initial accelerations (and friction) from the state at t = 0.
  void initialise(ChainSystem& sys);
  virtual std::unique_ptr<Integrator> clone() const = 0;
  const IntegratorStats& stats() const { return stats_; }

 protected:
  IntegratorStats stats_;
};

// Net of every force but friction on vehicle i (uses sys.conn_force_n).
inline double other_force(const ChainSystem& s, std::size_t i) {
  const std::size_t n = s.mass_kg.size();
  double f = s.drive_n[i];
  if (i > 0) f += s.conn_force_n[i - 1];
  if (i + 1 < n) f -= s.conn_force_n[i];
  return f;
}

// Friction of a vehicle at rest (stiction, ltd-model §1): holds it when it can.
inline double static_friction(double f_other, double cap) {
  if (f_other > cap) return -cap;
  if (f_other < -cap) return cap;
  return -f_other;
}

// "newmark" | "rk4"; throws std::invalid_argument.
std::unique_ptr<Integrator> make_integrator(const SimOptions& options, std::size_t vehicles);

}  // namespace ltd::engine
