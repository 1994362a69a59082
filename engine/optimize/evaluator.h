#pragma once
// Fitness evaluation of one cycle's chromosomes from one snapshot, sharing the
// simulation of common command prefixes (docs/optimize.md "Evaluation cost").
//
// Decisions drive the same master commands until the first point where their
// genes make them act differently, so their simulations are identical up to
// there. CycleEvaluator simulates each such prefix once and keeps CycleRun
// snapshots at the branch points:
//   1. the hold (EB at the hold level), common to every decision, until the
//      head speed reaches v_B: one branch point per v_B gene (every v_B at or
//      below the entry speed branches at the start);
//   2. the application with EB N_BC, common to the decisions that apply B at
//      the same step with the same N_BC, until the speed reaches v_C + lead:
//      one branch point per v_C gene;
//   3. C', the release and after, common to the decisions with the same B step
//      and N_BC, v_C, N_C'C'', until the speed is back at v_B inside the scene
//      (D): one branch point per v_B gene, or the end at the scene exit (then
//      shared by all of them).
// Each chromosome is simulated only from its last branch point on. The
// outcome is bit-identical to simulate_cycle from the snapshot (tested), so
// the GA's result does not depend on the sharing.
#include <atomic>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <tuple>
#include <utility>

#include "engine/optimize/cycle.h"
#include "engine/optimize/ga.h"
#include "engine/simulator.h"

namespace ltd::optimize {

class CycleEvaluator {
 public:
  // `ctx` is referenced and must outlive the evaluator; `start` is copied.
  // share_prefixes = false: every evaluation is a plain simulate_cycle.
  CycleEvaluator(const engine::Simulator& start, const CycleContext& ctx,
                 bool share_prefixes = true);
  CycleEvaluator(const CycleEvaluator&) = delete;
  CycleEvaluator& operator=(const CycleEvaluator&) = delete;

  // = simulate_cycle(start, ctx.decode(c), ctx); safe to call concurrently.
  CycleOutcome evaluate(Chromosome c) const;

  struct Stats {
    long evaluations = 0;
    long steps = 0;         // steps integrated (each prefix once, plus each chromosome's own part)
    long steps_direct = 0;  // steps the same evaluations take without sharing
    int snapshots = 0;      // branch-point snapshots kept
    double wait_s = 0.0;    // time spent waiting for a prefix another thread was simulating
  };
  Stats stats() const;

 private:
  using RunPtr = std::shared_ptr<const CycleRun>;
  using Slot = std::shared_future<RunPtr>;
  using Stops = std::map<int, Slot>;  // gene -> the chain's run stopped for that gene
  // The run of a chain stopped for gene g: continued from the nearest stop
  // already computed that comes earlier on the chain (lower gene when
  // `ascending`, higher otherwise), else from base(); computed once, other
  // callers wait for it.
  RunPtr stopped(Stops& stops, int g, bool ascending, const std::function<RunPtr()>& base,
                 const CycleDecision& chain, const CycleRun::Stop& stop) const;

  const CycleContext& ctx_;
  const bool share_;
  RunPtr origin_;  // the run before its first check
  mutable std::mutex mutex_;
  mutable Stops hold_;                                           // by v_B gene
  mutable std::map<std::pair<long, int>, Stops> braking_;        // (B step, N_BC) -> by v_C gene
  mutable std::map<std::tuple<long, int, int, int>, Stops> after_;  // (+ v_C, N_CC) -> by v_B gene
  mutable std::atomic<long> evaluations_{0}, steps_{0}, steps_direct_{0}, wait_ns_{0};
  mutable std::atomic<int> snapshots_{0};
};

}  // namespace ltd::optimize
