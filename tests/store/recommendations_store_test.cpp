// The recommendation projection (schema/0004_recommendations.sql) and its store
// API: append-only runs, the latest per scene x train class, round trip.
#include <gtest/gtest.h>

#include "service/store/recommendations.h"
#include "service/store/store.h"

namespace st = ltd::store;

namespace {

st::RecommendationRun make_run(const std::string& scene, const std::string& cls, double v_c) {
  st::RecommendationRun r;
  r.scene_id = scene;
  r.train_class = cls;
  r.line_name = "daqin-demo";
  r.formation = "HXD1 + C80×105 + HXD1 + C80×105";
  r.engine_version = "0.1.0";
  r.options = {{"seed", 7}, {"v_c", v_c}};
  r.seed = 7;
  r.generations = 40;
  r.population = 30;
  r.search_dt_s = 0.02;
  r.verify_dt_s = 0.005;
  r.entry_speed_kmh = 70;
  r.baseline = {{"max_force_kn", 900.5}};
  st::RecommendationCycle c;
  c.cycle = 0;
  c.chromosome = 0xA5C3;
  c.v_b_kmh = 70;
  c.v_c_kmh = v_c;
  c.n_bc = 0.5;
  c.n_cc = 0.78;
  c.max_tensile_kn = 210.25;
  c.max_compressive_kn = 640.5;
  c.t_run_s = 290.0;
  c.t_goal_s = 300.0;
  c.j = 950.75;
  c.outcome = {{"released", true}};
  c.convergence = nlohmann::json::array({{{"generation", 0}, {"best", 1200.0}, {"mean", 3000.0}}});
  c.evaluations = 512;
  r.cycles.push_back(c);
  return r;
}

}  // namespace

TEST(RecommendationStore, WritesAndReadsTheLatestPerSceneAndClass) {
  st::Store store(":memory:");
  ASSERT_GE(store.schema_version(), 4);
  auto& db = store.db();
  EXPECT_FALSE(st::current_recommendation(db, "daqin-demo:324.000-328.000", "21000t"));

  auto a = make_run("daqin-demo:324.000-328.000", "21000t", 38.0);
  auto b = make_run("daqin-demo:324.000-328.000", "21000t", 41.0);
  auto c = make_run("daqin-demo:324.000-328.000", "10000t", 35.0);
  const auto ia = st::write_recommendation(db, a);
  const auto ib = st::write_recommendation(db, b);
  const auto ic = st::write_recommendation(db, c);
  EXPECT_LT(ia, ib);
  EXPECT_EQ(a.parameter_hash.size(), 64u);
  EXPECT_NE(a.parameter_hash, b.parameter_hash);  // different options
  EXPECT_FALSE(a.created_at.empty());

  const auto cur = st::current_recommendation(db, "daqin-demo:324.000-328.000", "21000t");
  ASSERT_TRUE(cur);
  EXPECT_EQ(cur->id, ib);
  ASSERT_EQ(cur->cycles.size(), 1u);
  const auto& y = cur->cycles[0];
  EXPECT_EQ(y.chromosome, 0xA5C3);
  EXPECT_DOUBLE_EQ(y.v_c_kmh, 41.0);
  EXPECT_DOUBLE_EQ(y.n_cc, 0.78);
  EXPECT_DOUBLE_EQ(y.max_compressive_kn, 640.5);
  EXPECT_DOUBLE_EQ(y.j, 950.75);
  EXPECT_EQ(y.evaluations, 512);
  EXPECT_EQ(y.convergence.size(), 1u);
  EXPECT_EQ(y.outcome["released"], true);
  EXPECT_EQ(cur->seed, 7);
  EXPECT_EQ(cur->generations, 40);
  EXPECT_EQ(cur->population, 30);
  ASSERT_TRUE(cur->verify_dt_s);
  EXPECT_DOUBLE_EQ(*cur->verify_dt_s, 0.005);
  EXPECT_EQ(cur->baseline["max_force_kn"], 900.5);
  EXPECT_EQ(cur->engine_version, "0.1.0");
  EXPECT_EQ(cur->parameter_hash, b.parameter_hash);

  const auto other = st::current_recommendation(db, "daqin-demo:324.000-328.000", "10000t");
  ASSERT_TRUE(other);
  EXPECT_EQ(other->id, ic);
  EXPECT_EQ(st::current_recommendations(db).size(), 2u);
}

TEST(RecommendationStore, AppendOnlyAndChecked) {
  st::Store store(":memory:");
  auto& db = store.db();
  auto a = make_run("s:1.000-5.000", "21000t", 40.0);
  st::write_recommendation(db, a);
  EXPECT_THROW(db.exec("UPDATE recommendation_runs SET seed = 8"), st::SqliteError);
  EXPECT_THROW(db.exec("DELETE FROM recommendation_cycles"), st::SqliteError);
  auto bad = make_run("s:1.000-5.000", "21000t", 40.0);
  bad.cycles[0].chromosome = 70000;  // not a 16-bit chromosome
  EXPECT_THROW(st::write_recommendation(db, bad), st::SqliteError);
  // The failed write left nothing behind (one transaction).
  EXPECT_EQ(st::current_recommendation(db, "s:1.000-5.000", "21000t")->id, a.id);
  auto empty = make_run("", "21000t", 40.0);
  EXPECT_THROW(st::write_recommendation(db, empty), std::invalid_argument);
}
