#include "engine/optimize/evaluator.h"

#include <chrono>
#include <exception>
#include <limits>

namespace ltd::optimize {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
using Stop = CycleRun::Stop;

bool ready(const std::shared_future<std::shared_ptr<const CycleRun>>& f) {
  return f.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}
}  // namespace

CycleEvaluator::CycleEvaluator(const engine::Simulator& start, const CycleContext& ctx,
                               bool share_prefixes)
    : ctx_(ctx), share_(share_prefixes), origin_(std::make_shared<const CycleRun>(start, ctx)) {}

CycleEvaluator::RunPtr CycleEvaluator::stopped(Stops& stops, int g, bool ascending,
                                               const std::function<RunPtr()>& base,
                                               const CycleDecision& chain, const Stop& stop) const {
  std::promise<RunPtr> promise;
  RunPtr from;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    if (auto it = stops.find(g); it != stops.end()) {
      const Slot slot = it->second;
      lock.unlock();
      if (!ready(slot)) {  // being computed by another evaluation
        const auto t0 = std::chrono::steady_clock::now();
        slot.wait();
        wait_ns_ += std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::steady_clock::now() - t0)
                        .count();
      }
      return slot.get();
    }
    const auto it = stops.emplace(g, promise.get_future().share()).first;
    if (ascending) {
      for (auto r = std::make_reverse_iterator(it); r != stops.rend(); ++r)
        if (ready(r->second)) {
          from = r->second.get();
          break;
        }
    } else {
      for (auto r = std::next(it); r != stops.end(); ++r)
        if (ready(r->second)) {
          from = r->second.get();
          break;
        }
    }
  }
  try {
    if (!from) from = base();
    CycleRun run(*from);
    run.advance(chain, stop);
    steps_ += run.steps() - from->steps();
    ++snapshots_;
    auto out = std::make_shared<const CycleRun>(std::move(run));
    promise.set_value(out);
    return out;
  } catch (...) {
    promise.set_exception(std::current_exception());
    throw;
  }
}

CycleOutcome CycleEvaluator::evaluate(Chromosome c) const {
  const CycleDecision d = ctx_.decode(c);
  ++evaluations_;
  if (!share_) {
    CycleRun run(*origin_);
    run.advance(d);
    steps_ += run.steps();
    steps_direct_ += run.steps();
    return run.finish(d);
  }
  const int g0 = gene(c, 0), g1 = gene(c, 1), g2 = gene(c, 2), g3 = gene(c, 3);
  // 1. The hold, stopped where v_B applies B (never applying itself).
  const RunPtr hold = stopped(
      hold_, g0, true, [&] { return origin_; }, CycleDecision{kInf, 0.0, 0.0, 0.0},
      Stop{Stop::Kind::kBrakeAt, d.v_b_kmh});
  // 2. From there, the application with N_BC (whatever v_B: it is not used
  // again before D), stopped where v_C reaches C' or C. The hold's stops are
  // told apart by their step (and whether the cycle already ended there).
  const long at_b = 2 * hold->steps() + (hold->phase() == CycleRun::Phase::kDone ? 1 : 0);
  Stops* braking;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    braking = &braking_[{at_b, g2}];
  }
  const RunPtr cprime = stopped(
      *braking, g1, false, [&] { return hold; }, CycleDecision{-kInf, -kInf, d.n_bc, 0.0},
      Stop{Stop::Kind::kCprimeAt, d.v_c_kmh});
  // 3. From there, C' with N_C'C'', the release and after (never at D),
  // stopped where v_B ends the cycle at D.
  Stops* after;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    after = &after_[{at_b, g2, g1, g3}];
  }
  const RunPtr next = stopped(
      *after, g0, true, [&] { return cprime; }, CycleDecision{kInf, d.v_c_kmh, d.n_bc, d.n_cc},
      Stop{Stop::Kind::kNextAt, d.v_b_kmh});
  CycleRun run(*next);
  run.advance(d);
  steps_ += run.steps() - next->steps();
  steps_direct_ += run.steps();
  return run.finish(d);
}

CycleEvaluator::Stats CycleEvaluator::stats() const {
  Stats s;
  s.evaluations = evaluations_.load();
  s.steps = steps_.load();
  s.steps_direct = steps_direct_.load();
  s.snapshots = snapshots_.load();
  s.wait_s = static_cast<double>(wait_ns_.load()) * 1e-9;
  return s;
}

}  // namespace ltd::optimize
