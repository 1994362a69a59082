// The cycle driving policy, its constraints and the optimisation on the demo
// line's 4 km −10.5 ‰ downgrade (data/lines/daqin-demo.json, km 324–328) with
// the 20,000 t train "HXD1 + C80×105 + HXD1 + C80×105" entering at 70 km/h.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "engine/analysis/scenes.h"
#include "engine/optimize/scene_optimizer.h"

namespace opt = ltd::optimize;
namespace eng = ltd::engine;

namespace {

const double kSearchDt = opt::default_search_options().dt_s;  // docs/optimize.md "Step size"
constexpr double kFineDt = 0.005;   // fleet default (docs/engine.md "Step size")

// The demo line file in travel coordinates (km posts increase along travel,
// origin_km = position 0): read directly so this suite needs no store code.
eng::LineProfile load_demo_line(double* origin_km) {
  std::ifstream in(std::string(LTD_SOURCE_DIR) + "/data/lines/daqin-demo.json");
  if (!in) throw std::runtime_error("data/lines/daqin-demo.json missing");
  const nlohmann::json j = nlohmann::json::parse(in);
  if (j.at("km_direction") != "increasing") throw std::runtime_error("expected increasing km");
  const double o = j.at("origin_km").get<double>();
  *origin_km = o;
  std::vector<eng::GradeSection> g;
  std::vector<eng::CurveSection> c;
  std::vector<eng::LimitSection> l;
  auto m = [o](const nlohmann::json& x, const char* k) {
    return (x.at(k).get<double>() - o) * 1000;
  };
  for (const auto& x : j.at("grades"))
    g.push_back({m(x, "from_km"), m(x, "to_km"), x.at("permille")});
  for (const auto& x : j.at("curves"))
    c.push_back({m(x, "from_km"), m(x, "to_km"), x.at("radius_m")});
  for (const auto& x : j.at("speed_limits"))
    l.push_back({m(x, "from_km"), m(x, "to_km"), x.at("limit_kmh")});
  return eng::LineProfile(g, c, l);
}

struct Demo {
  eng::LineProfile line;
  ltd::analysis::Scene scene;
  ltd::analysis::Scene long_scene;  // the 13 km downgrade (70 km/h limit)
  eng::TrainSetup setup;
  opt::CycleContext ctx;
  std::optional<eng::Simulator> search, fine;
};

const Demo& demo() {
  static const std::unique_ptr<Demo> d = [] {
    auto d = std::make_unique<Demo>();
    double origin_km = 0;
    d->line = load_demo_line(&origin_km);
    const auto scenes = ltd::analysis::detect_long_downgrades(
        d->line, "daqin-demo", ltd::analysis::KmPostFrame{origin_km * 1000.0, 1});
    for (const auto& s : scenes) {
      if (std::abs(s.length_m - 4000.0) < 1.0) d->scene = s;
      if (s.length_m > 10000.0) d->long_scene = s;
    }
    d->setup = opt::train_setup("HXD1 + C80×105 + HXD1 + C80×105");
    d->ctx.line = &d->line;
    d->ctx.scene_from_m = d->scene.from_m;
    d->ctx.scene_to_m = d->scene.to_m;
    const double approach = d->setup.consist.total_length_m() + 500.0;
    eng::SimOptions s = opt::default_search_options(), f;
    f.dt_s = kFineDt;
    d->search.emplace(opt::make_entry_state(d->setup, d->line, s, d->scene.from_m, 70, approach));
    d->fine.emplace(opt::make_entry_state(d->setup, d->line, f, d->scene.from_m, 70, approach));
    return d;
  }();
  return *d;
}

const opt::CycleDecision kReference{70.0, 31.0, 0.9, 0.9};  // typical low-release-speed driving

}  // namespace

TEST(DemoLine, SceneAndTrainAreTheSpecifiedOnes) {
  const Demo& d = demo();
  EXPECT_NEAR(d.scene.length_m, 4000.0, 1.0);
  EXPECT_NEAR(d.scene.mean_grade_permille, -10.5, 0.05);
  EXPECT_EQ(d.setup.consist.vehicles.size(), 212u);
  EXPECT_EQ(d.setup.consist.loco_groups, 2);
  EXPECT_EQ(opt::train_class_of(d.setup.consist), "21000t");
  EXPECT_NEAR(d.search->state().speed_ms[0] * 3.6, 70.0, 1.5);  // entry speed at A
  EXPECT_NEAR(d.fine->state().speed_ms[0] * 3.6, 70.0, 1.5);
  EXPECT_NEAR(opt::head_position_m(*d.search), d.scene.from_m, 1.0);
}

TEST(DemoLine, GeneRangesAndLineLimit) {
  opt::CycleContext ctx = demo().ctx;
  const auto lo = ctx.decode(opt::make_chromosome(0, 0, 0, 0));
  const auto hi = ctx.decode(opt::make_chromosome(15, 15, 15, 15));
  EXPECT_DOUBLE_EQ(lo.v_b_kmh, 60.0);
  EXPECT_DOUBLE_EQ(lo.v_c_kmh, 30.0);
  EXPECT_DOUBLE_EQ(lo.n_bc, 0.3);
  EXPECT_DOUBLE_EQ(lo.n_cc, 0.3);
  EXPECT_DOUBLE_EQ(hi.v_b_kmh, 75.0);  // 80 km/h limit on this scene: not binding
  EXPECT_DOUBLE_EQ(hi.v_c_kmh, 45.0);
  EXPECT_DOUBLE_EQ(hi.n_bc, 0.9);
  EXPECT_DOUBLE_EQ(hi.n_cc, 0.9);
  EXPECT_DOUBLE_EQ(ctx.decode(opt::make_chromosome(0, 2, 0, 0)).v_c_kmh, 32.0);  // 1 km/h steps
  for (unsigned c = 0; c < 65536; ++c)
    ASSERT_EQ(ctx.encode(ctx.decode(static_cast<opt::Chromosome>(c))), c);
  ctx.scene_from_m = demo().long_scene.from_m;  // 70 km/h limit: v_B <= 68
  ctx.scene_to_m = demo().long_scene.to_m;
  EXPECT_DOUBLE_EQ(ctx.lowest_limit_kmh(), 70.0);
  EXPECT_DOUBLE_EQ(ctx.decode(opt::make_chromosome(15, 0, 0, 0)).v_b_kmh, 68.0);
}

TEST(DemoLine, CyclePolicyKeyPointsAndSnapshot) {
  const Demo& d = demo();
  const double t0 = d.search->time_s();
  const auto o = opt::simulate_cycle(*d.search, kReference, d.ctx);
  EXPECT_EQ(d.search->time_s(), t0);  // the snapshot is not touched
  ASSERT_TRUE(o.applied);
  ASSERT_TRUE(o.released);
  EXPECT_GE(o.speed_b_kmh, kReference.v_b_kmh - 1.5);
  EXPECT_LE(o.speed_c_kmh, kReference.v_c_kmh);
  EXPECT_GT(o.speed_c_kmh, kReference.v_c_kmh - 0.2);  // checked every step (dt 0.05 s)
  EXPECT_LT(o.t_b_s, o.t_cprime_s);
  EXPECT_LE(o.t_cprime_s, o.t_c_s);
  EXPECT_NEAR(o.t_cdprime_s - o.t_c_s, d.ctx.policy.cdprime_after_s, 0.1 + 1e-9);  // control period
  EXPECT_GE(o.t_end_s, o.t_c_s + d.ctx.policy.release_window_s - 1e-9);
  EXPECT_TRUE(o.ends_at_exit);  // one cycle per 4 km at this release speed
  EXPECT_GE(o.pos_end_m, d.scene.to_m);
  EXPECT_GT(o.max_compressive_kn, 100.0);
  EXPECT_GT(o.max_tensile_kn, 10.0);
  EXPECT_NEAR(o.t_goal_s, 300.0 * o.distance_m / 4000.0, 1e-9);
  EXPECT_NEAR(o.objective,
              10 * std::abs(o.t_run_s - o.t_goal_s) + o.max_tensile_kn + o.max_compressive_kn,
              1e-6);
  EXPECT_TRUE(o.feasible()) << nlohmann::json(o).dump();
  EXPECT_EQ(o.j, o.objective);
  std::printf("reference cycle (dt %.3f): %s\n", kSearchDt, nlohmann::json(o).dump().c_str());

  // Pure function of the decision, also when evaluated concurrently.
  double j1 = 0, j2 = 0;
  std::thread a([&] { j1 = opt::simulate_cycle(*d.search, kReference, d.ctx).j; });
  std::thread b([&] { j2 = opt::simulate_cycle(*d.search, kReference, d.ctx).j; });
  a.join();
  b.join();
  EXPECT_EQ(j1, o.j);
  EXPECT_EQ(j2, o.j);
}

TEST(DemoLine, ConstraintsArePenalised) {
  const Demo& d = demo();
  opt::CycleContext ctx = d.ctx;
  ctx.constraints.coupler_limit_kn = 50.0;  // any real cycle exceeds it
  opt::CycleDecision low = kReference;
  low.v_c_kmh = 25.0;  // release below the 30 km/h minimum
  low.n_bc = 0.99;     // full EB level
  const auto o = opt::simulate_cycle(*d.search, low, ctx);
  std::set<std::string> seen;
  for (const auto& v : o.violations) seen.insert(v.constraint);
  EXPECT_TRUE(seen.count("coupler_force"));
  EXPECT_TRUE(seen.count("release_speed"));
  EXPECT_TRUE(seen.count("eb_full"));
  EXPECT_FALSE(o.feasible());
  EXPECT_GE(o.penalty, 3 * ctx.constraints.penalty_base);
  EXPECT_EQ(o.j, o.objective + o.penalty);

  // Recharge: with a required recharge time longer than the cycle, a cycle that
  // re-applies inside the scene violates it. The hold level 0.3 lets the speed
  // climb back to v_B = 60 quickly after a release at 45.
  ctx = d.ctx;
  ctx.policy.hold_eb_level = 0.3;
  ctx.constraints.recharge_time_s = [](double) { return 1e5; };
  const auto r = opt::simulate_cycle(*d.search, {60.0, 45.0, 0.3, 0.3}, ctx);
  ASSERT_TRUE(r.released);
  if (!r.ends_at_exit) {
    EXPECT_TRUE(std::isfinite(r.release_time_s));
    bool recharge = false;
    for (const auto& v : r.violations) recharge |= v.constraint == "recharge";
    EXPECT_TRUE(recharge);
  } else {
    ADD_FAILURE() << "expected a second application inside the scene: " << nlohmann::json(r).dump();
  }
}

TEST(DemoLine, OptimisedManipulationLowersCouplerForceWithinConstraints) {
  const Demo& d = demo();
  opt::SceneOptimizeOptions so;
  // A small budget (unit-test time on a shared machine); the full 30 x 40 run
  // is bench/optimize_bench.
  so.ga.population = 10;
  so.ga.generations = 6;
  so.ga.threads = 2;
  so.ga.seed = 1;
  const auto rec = opt::optimize_scene(*d.search, &*d.fine, d.ctx, so);
  const auto ref = opt::drive_scene(*d.fine, kReference, d.ctx);
  ASSERT_FALSE(rec.cycles.empty());
  ASSERT_FALSE(ref.empty());
  for (const auto& c : rec.cycles) {
    ASSERT_TRUE(c.verified);
    const opt::CycleOutcome& o = *c.verified;
    std::printf("cycle %d search: %s\n", c.cycle, nlohmann::json(c.outcome).dump().c_str());
    std::printf("cycle %d fine:   %s\n", c.cycle, nlohmann::json(o).dump().c_str());
    // Every constraint of §8, checked on the fine-step re-run.
    EXPECT_TRUE(o.feasible()) << nlohmann::json(o).dump();
    EXPECT_TRUE(c.outcome.feasible());
    EXPECT_GE(d.ctx.policy.reduction_kpa, 50.0);
    EXPECT_LE(d.ctx.policy.reduction_kpa, 170.0);
    if (o.released) {
      EXPECT_GE(o.speed_c_kmh, 30.0);
    }
    EXPECT_LT(o.decision.n_bc, 0.98);
    EXPECT_LT(o.decision.n_cc, 0.98);
    EXPECT_LE(o.max_tensile_kn, 2250.0);
    EXPECT_LE(o.max_compressive_kn, 2250.0);
    if (std::isfinite(o.release_time_s)) {
      EXPECT_GE(o.release_time_s, o.recharge_needed_s);
    }
    EXPECT_LE(o.max_speed_kmh, 80.0);  // line limit on km 320-344
    EXPECT_LT(o.decision.v_b_kmh, 80.0);
  }
  const double f_ref = opt::max_force_kn(ref), f_rec = rec.max_force_kn();
  const double pct = 100.0 * (f_ref - f_rec) / f_ref;
  std::printf(
      "max |coupler force| reference %.1f kN, optimised %.1f kN: %.1f %% lower "
      "(%d evaluations, %.1f s)\n",
      f_ref, f_rec, pct, rec.evaluations, rec.wall_s);
  EXPECT_GT(pct, 10.0);  // "clearly below"
  // The GA improved on its own initial population.
  const auto& curve = rec.cycles[0].ga.curve;
  EXPECT_LE(curve.back().best, curve.front().best);
  EXPECT_LT(curve.back().mean, curve.front().mean);
}

// Prefix sharing (CycleEvaluator) gives bit-identical outcomes to a plain
// simulate_cycle from the snapshot, whatever the order of the requests (deep
// branch points before shallow ones, repeats), for cycles ending at the exit
// and at D, and when two threads share the snapshots.
TEST(DemoLine, SharedPrefixEvaluationIsIdenticalToDirectSimulation) {
  const Demo& d = demo();
  // Genes (v_B, v_C, N_BC, N_CC): v_B 60 (B at once) and 73/75 (after a hold),
  // several v_C of one (v_B, N_BC) group, lowest v_C first.
  const std::vector<opt::Chromosome> cs = {
      opt::make_chromosome(10, 1, 3, 6),   opt::make_chromosome(10, 12, 3, 6),
      opt::make_chromosome(10, 7, 3, 2),   opt::make_chromosome(10, 7, 3, 14),
      opt::make_chromosome(10, 15, 3, 6),  opt::make_chromosome(0, 7, 9, 9),
      opt::make_chromosome(15, 2, 1, 11),  opt::make_chromosome(13, 10, 1, 4),
      opt::make_chromosome(15, 9, 1, 11),  opt::make_chromosome(10, 1, 3, 6),
      opt::make_chromosome(13, 0, 15, 15), opt::make_chromosome(13, 15, 15, 0),
      // v_B 60, 65, 69 all apply B at once (entry ~69.8 km/h) and differ only
      // at D; a high v_C and low EB levels make D happen inside the scene.
      opt::make_chromosome(9, 15, 0, 0),   opt::make_chromosome(0, 15, 0, 0),
      opt::make_chromosome(5, 15, 0, 0),   opt::make_chromosome(5, 7, 3, 2)};
  std::vector<std::string> direct;
  for (opt::Chromosome c : cs)
    direct.push_back(
        nlohmann::json(opt::simulate_cycle(*d.search, d.ctx.decode(c), d.ctx)).dump());

  const opt::CycleEvaluator shared(*d.search, d.ctx);
  std::vector<std::string> got(cs.size());
  std::thread other([&] {
    for (std::size_t i = 1; i < cs.size(); i += 2)
      got[i] = nlohmann::json(shared.evaluate(cs[i])).dump();
  });
  for (std::size_t i = 0; i < cs.size(); i += 2)
    got[i] = nlohmann::json(shared.evaluate(cs[i])).dump();
  other.join();
  for (std::size_t i = 0; i < cs.size(); ++i)
    EXPECT_EQ(got[i], direct[i]) << "chromosome " << cs[i];
  const auto st = shared.stats();
  EXPECT_EQ(st.evaluations, static_cast<long>(cs.size()));
  EXPECT_LT(st.steps, st.steps_direct);  // the prefixes were shared
  std::printf("shared prefixes: %ld of %ld steps, %d snapshots\n", st.steps, st.steps_direct,
              st.snapshots);

  std::set<bool> at_d;  // both kinds of cycle end are covered
  for (const std::string& o : got)
    at_d.insert(!nlohmann::json::parse(o).at("ends_at_exit").get<bool>());
  EXPECT_EQ(at_d.size(), 2u);

  const opt::CycleEvaluator plain(*d.search, d.ctx, false);
  EXPECT_EQ(nlohmann::json(plain.evaluate(cs[6])).dump(), direct[6]);
  EXPECT_EQ(plain.stats().steps, plain.stats().steps_direct);
}

// The GA's result does not depend on the prefix sharing (same seed, same best
// chromosome, curve and evaluation count).
TEST(DemoLine, PrefixSharingDoesNotChangeTheGaResult) {
  const Demo& d = demo();
  opt::SceneOptimizeOptions so;
  so.ga.population = 8;
  so.ga.generations = 3;
  so.ga.threads = 2;
  so.ga.seed = 7;
  so.max_cycles = 1;
  const auto a = opt::optimize_scene(*d.search, nullptr, d.ctx, so);
  so.share_prefixes = false;
  const auto b = opt::optimize_scene(*d.search, nullptr, d.ctx, so);
  ASSERT_EQ(a.cycles.size(), 1u);
  ASSERT_EQ(b.cycles.size(), 1u);
  const auto &x = a.cycles[0], &y = b.cycles[0];
  EXPECT_EQ(x.chromosome, y.chromosome);
  EXPECT_EQ(x.ga.evaluations, y.ga.evaluations);
  ASSERT_EQ(x.ga.curve.size(), y.ga.curve.size());
  for (std::size_t g = 0; g < x.ga.curve.size(); ++g) {
    EXPECT_EQ(x.ga.curve[g].best, y.ga.curve[g].best);
    EXPECT_EQ(x.ga.curve[g].mean, y.ga.curve[g].mean);
    EXPECT_EQ(x.ga.curve[g].best_chromosome, y.ga.curve[g].best_chromosome);
  }
  EXPECT_EQ(nlohmann::json(x.outcome).dump(), nlohmann::json(y.outcome).dump());
  EXPECT_LT(x.evaluation.steps, y.evaluation.steps);
  EXPECT_EQ(x.evaluation.steps_direct, y.evaluation.steps);
}
