// GET /api/v1/drivers, /api/v1/drivers/{id}/feedback (docs/api.md).
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "service/http/api_util.h"
#include "service/http/context.h"
#include "service/store/recommendations.h"

namespace ltd::http {
namespace {

using nlohmann::json;

// Trip score under a profile = mean of its scene totals (docs/api.md).
constexpr const char* kTripScores =
    "SELECT trip_id, AVG(total) AS score FROM current_scores WHERE profile = ?1 GROUP BY trip_id";

json drivers_list(store::Connection& db, const std::string& profile, const Principal& who) {
  std::string sql = std::string("WITH ts AS (") + kTripScores +
                    "), tv AS (SELECT trip_id, COUNT(*) AS n FROM current_rule_violations "
                    "GROUP BY trip_id) "
                    "SELECT t.driver_id, MAX(t.driver_name), COUNT(*), COUNT(ts.score), "
                    "AVG(ts.score), MAX(ts.score), MIN(ts.score), MAX(t.start_ms), "
                    "IFNULL(SUM(tv.n), 0) FROM trips t LEFT JOIN ts ON ts.trip_id = t.id "
                    "LEFT JOIN tv ON tv.trip_id = t.id WHERE t.driver_id IS NOT NULL";
  if (who.role == Role::Driver) sql += " AND t.driver_id = ?2";
  sql += " GROUP BY t.driver_id ORDER BY AVG(ts.score) DESC NULLS LAST, t.driver_id";
  auto st = db.prepare(sql);
  st.bind(1, profile);
  if (who.role == Role::Driver) st.bind(2, who.driver_id);
  json drivers = json::array();
  int rank = 0;
  while (st.step()) {
    json d{{"driver_id", st.text(0)},  {"driver_name", column_json(st, 1)},
           {"trips", st.int64(2)},     {"scored_trips", st.int64(3)},
           {"mean_score", column_json(st, 4)}, {"best_score", column_json(st, 5)},
           {"worst_score", column_json(st, 6)}, {"last_trip_ms", column_json(st, 7)},
           {"violations", st.int64(8)}};
    d["rank"] = st.is_null(4) ? json(nullptr) : json(++rank);
    drivers.push_back(std::move(d));
  }
  return {{"profile", profile}, {"drivers", drivers}};
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

json num(double v) { return std::isfinite(v) ? json(std::round(v * 100.0) / 100.0) : json(nullptr); }

// The key points a feedback compares, from key_points rows: name, unit, the
// point and column they come from.
struct KeyPointDef {
  const char* name;
  const char* unit;
  const char* point;
  const char* column;
};
constexpr KeyPointDef kKeyPoints[] = {
    {"v_B", "km/h", "B", "speed_kmh"},
    {"v_C", "km/h", "C", "speed_kmh"},
    {"reduction", "kPa", "B", "reduction_kpa"},
    {"N_BC1", "level", "B", "n_b_cprime"},
    {"N_C1C2", "level", "B", "n_cprime_cdprime"},
    {"N_C2D", "level", "B", "n_cdprime_d"},
    {"release_to_next", "s", "B", "release_time_s"},
};

// Per (trip, scene): the median of each key point over the trip's cycles.
using TripKeyPoints = std::map<std::string, double>;

std::map<std::pair<std::int64_t, std::string>, TripKeyPoints> key_points_of(
    store::Connection& db, const std::string& where, const std::string& bind) {
  std::map<std::pair<std::int64_t, std::string>, std::map<std::string, std::vector<double>>> raw;
  auto st = db.prepare(
      "SELECT k.trip_id, k.scene_id, k.point, k.speed_kmh, k.reduction_kpa, k.n_b_cprime, "
      "k.n_cprime_cdprime, k.n_cdprime_d, k.release_time_s FROM current_key_points k " +
      where);
  if (!bind.empty()) st.bind(1, bind);
  while (st.step()) {
    auto& m = raw[{st.int64(0), st.text(1)}];
    const std::string point = st.text(2);
    for (const auto& d : kKeyPoints) {
      if (point != d.point) continue;
      int col = std::string(d.column) == "speed_kmh"          ? 3
                : std::string(d.column) == "reduction_kpa"    ? 4
                : std::string(d.column) == "n_b_cprime"       ? 5
                : std::string(d.column) == "n_cprime_cdprime" ? 6
                : std::string(d.column) == "n_cdprime_d"      ? 7
                                                              : 8;
      if (!st.is_null(col)) m[d.name].push_back(st.real(col));
    }
  }
  std::map<std::pair<std::int64_t, std::string>, TripKeyPoints> out;
  for (auto& [k, m] : raw)
    for (auto& [name, values] : m) out[k][name] = median(values);
  return out;
}

std::string fmt(double v, int decimals = 0) {
  std::ostringstream ss;
  ss.setf(std::ios::fixed);
  ss.precision(decimals);
  // Rounded as the JSON numbers are (num), so a sentence quotes what the key
  // points show.
  ss << std::round(v * 100.0) / 100.0;
  return ss.str();
}

// The train class the driver drove most on the scene (ties: the smallest
// name); "" when he has no result there.
std::string driver_train_class(store::Connection& db, const std::string& scene_id,
                               const std::string& driver_id) {
  auto st = db.prepare(
      "SELECT train_class FROM current_scene_results WHERE scene_id = ?1 AND driver_id = ?2 "
      "GROUP BY train_class ORDER BY COUNT(*) DESC, train_class LIMIT 1");
  st.bind(1, scene_id).bind(2, driver_id);
  return st.step() && !st.is_null(0) ? st.text(0) : std::string();
}

// Recommended key points (median over the optimised cycles, as the driver's
// are medians over his cycles): v_B, v_C, reduction, N_BC1 (= N_BC), N_C1C2
// (= N_C'C''). The optimiser has no N_C''D or release-to-next variable.
std::map<std::string, double> recommended_key_points(const store::RecommendationRun& run) {
  std::vector<double> vb, vc, red, nbc, ncc;
  for (const auto& c : run.cycles) {
    vb.push_back(c.v_b_kmh);
    vc.push_back(c.v_c_kmh);
    red.push_back(c.reduction_kpa);
    nbc.push_back(c.n_bc);
    ncc.push_back(c.n_cc);
  }
  if (run.cycles.empty()) return {};
  return {{"v_B", median(vb)},
          {"v_C", median(vc)},
          {"reduction", median(red)},
          {"N_BC1", median(nbc)},
          {"N_C1C2", median(ncc)}};
}

json recommendation_json(const store::RecommendationRun& run) {
  json cycles = json::array();
  for (const auto& c : run.cycles)
    cycles.push_back({{"cycle", c.cycle + 1},
                      {"v_b_kmh", num(c.v_b_kmh)},
                      {"v_c_kmh", num(c.v_c_kmh)},
                      {"n_bc", num(c.n_bc)},
                      {"n_cc", num(c.n_cc)},
                      {"reduction_kpa", num(c.reduction_kpa)},
                      {"max_tensile_kn", num(c.max_tensile_kn)},
                      {"max_compressive_kn", num(c.max_compressive_kn)},
                      {"t_run_s", num(c.t_run_s)},
                      {"feasible", c.feasible}});
  return {{"run_id", run.id},          {"train_class", run.train_class},
          {"created_at", run.created_at}, {"engine_version", run.engine_version},
          {"feasible", run.feasible},  {"cycles", cycles}};
}

// "On S, the optimised manipulation for 21000t trains: brake at 67 km/h instead
// of 70 km/h, release at 40 km/h instead of 31 km/h; hold electric braking
// near 40 % during the application and near 55 % around the release instead
// of 90 %." A value is quoted "instead of" the driver's median when it differs
// by at least 2 km/h, 10 kPa or 5 % of EB level.
std::string recommendation_advice(const std::string& scene_id, const std::string& train_class,
                                  const std::map<std::string, double>& rec,
                                  std::map<std::string, double>& my) {
  bool differs = false;
  auto instead = [&](const char* name, double scale, double threshold, const char* unit) {
    const double d = my[name];
    if (!std::isfinite(d)) return std::string();
    if (std::abs(rec.at(name) - d) < threshold) return std::string();
    differs = true;
    return " instead of " + fmt(scale * d) + unit;
  };
  std::vector<std::string> speed, eb;
  if (rec.count("v_B"))
    speed.push_back("brake at " + fmt(rec.at("v_B")) + " km/h" + instead("v_B", 1, 2, " km/h"));
  if (rec.count("v_C"))
    speed.push_back("release at " + fmt(rec.at("v_C")) + " km/h" + instead("v_C", 1, 2, " km/h"));
  if (rec.count("reduction"))
    speed.push_back("reduce the pipe by " + fmt(rec.at("reduction")) + " kPa" +
                    instead("reduction", 1, 10, " kPa"));
  if (rec.count("N_BC1"))
    eb.push_back("near " + fmt(100 * rec.at("N_BC1")) + " % during the application" +
                 instead("N_BC1", 100, 0.05, " %"));
  if (rec.count("N_C1C2"))
    eb.push_back("near " + fmt(100 * rec.at("N_C1C2")) + " % around the release" +
                 instead("N_C1C2", 100, 0.05, " %"));
  std::string s;
  for (std::size_t i = 0; i < speed.size(); ++i) s += (i ? ", " : "") + speed[i];
  if (!eb.empty()) {
    s += (s.empty() ? "" : "; ") + std::string("hold electric braking ") + eb[0];
    if (eb.size() > 1) s += " and " + eb[1];
  }
  return "On " + scene_id + (differs ? ", the optimised manipulation for "
                                     : ", you drive close to the optimised manipulation for ") +
         train_class + " trains: " + s + ".";
}

json feedback(store::Connection& db, const std::string& driver_id, const std::string& profile) {
  auto who = db.prepare("SELECT MAX(driver_name), COUNT(*) FROM trips WHERE driver_id = ?1");
  who.bind(1, driver_id);
  who.step();
  if (who.int64(1) == 0) throw ApiError(404, "NotFound", "no such driver");
  json out{{"driver", {{"driver_id", driver_id}, {"driver_name", column_json(who, 0)}}},
           {"profile", profile}};

  // Trips with their score under the chosen profile, and the trend per profile.
  json trips = json::array();
  json trend = json::object();
  {
    auto st = db.prepare(
        "SELECT t.id, t.start_ms, t.train_number, s.profile, AVG(s.total) FROM trips t "
        "LEFT JOIN current_scores s ON s.trip_id = t.id WHERE t.driver_id = ?1 "
        "GROUP BY t.id, s.profile ORDER BY t.start_ms, t.id");
    st.bind(1, driver_id);
    std::map<std::int64_t, json> by_trip;
    std::vector<std::int64_t> order;
    while (st.step()) {
      const std::int64_t id = st.int64(0);
      if (!by_trip.count(id)) {
        order.push_back(id);
        by_trip[id] = {{"trip_id", id},
                       {"start_ms", st.int64(1)},
                       {"train_number", column_json(st, 2)},
                       {"score", nullptr}};
      }
      if (st.is_null(3)) continue;
      const std::string p = st.text(3);
      if (p == profile) by_trip[id]["score"] = st.real(4);
      trend[p].push_back({{"trip_id", id}, {"start_ms", st.int64(1)}, {"total", st.real(4)}});
    }
    for (auto id : order) trips.push_back(by_trip[id]);
  }
  out["trips"] = trips;
  out["trend"] = trend;

  // Key points per scene: the driver's median over his trips against the
  // cohort's best trip (highest total under the profile) in that scene.
  auto mine = key_points_of(
      db, "JOIN trips t ON t.id = k.trip_id WHERE t.driver_id = ?1", driver_id);
  std::map<std::string, std::vector<const TripKeyPoints*>> mine_by_scene;
  for (const auto& [k, v] : mine) mine_by_scene[k.second].push_back(&v);

  json scenes = json::array();
  std::vector<std::string> advice;
  for (const auto& [scene_id, list] : mine_by_scene) {
    // Cohort best trip of this scene.
    auto best = db.prepare(
        "SELECT s.trip_id, s.total FROM current_scores s WHERE s.scene_id = ?1 AND s.profile = ?2 "
        "ORDER BY s.total DESC, s.trip_id LIMIT 1");
    best.bind(1, scene_id).bind(2, profile);
    std::optional<std::int64_t> best_trip;
    if (best.step()) best_trip = best.int64(0);
    TripKeyPoints best_kp;
    if (best_trip) {
      auto st = db.prepare(
          "SELECT point, speed_kmh, reduction_kpa, n_b_cprime, n_cprime_cdprime, n_cdprime_d, "
          "release_time_s FROM current_key_points WHERE trip_id = ?1 AND scene_id = ?2");
      st.bind(1, *best_trip).bind(2, scene_id);
      std::map<std::string, std::vector<double>> raw;
      while (st.step()) {
        const std::string point = st.text(0);
        if (point == "B") {
          if (!st.is_null(1)) raw["v_B"].push_back(st.real(1));
          if (!st.is_null(2)) raw["reduction"].push_back(st.real(2));
          if (!st.is_null(3)) raw["N_BC1"].push_back(st.real(3));
          if (!st.is_null(4)) raw["N_C1C2"].push_back(st.real(4));
          if (!st.is_null(5)) raw["N_C2D"].push_back(st.real(5));
          if (!st.is_null(6)) raw["release_to_next"].push_back(st.real(6));
        } else if (point == "C" && !st.is_null(1)) {
          raw["v_C"].push_back(st.real(1));
        }
      }
      for (auto& [n, v] : raw) best_kp[n] = median(v);
    }
    // The optimiser's recommendation for the driver's train class here.
    const std::string train_class = driver_train_class(db, scene_id, driver_id);
    std::optional<store::RecommendationRun> rec_run;
    if (!train_class.empty()) rec_run = store::current_recommendation(db, scene_id, train_class);
    std::map<std::string, double> rec;
    if (rec_run) rec = recommended_key_points(*rec_run);
    json kps = json::array();
    std::map<std::string, double> my;
    for (const auto& d : kKeyPoints) {
      std::vector<double> vals;
      for (const TripKeyPoints* t : list) {
        auto it = t->find(d.name);
        if (it != t->end() && std::isfinite(it->second)) vals.push_back(it->second);
      }
      my[d.name] = median(vals);
      auto b = best_kp.find(d.name);
      kps.push_back({{"name", d.name},
                     {"unit", d.unit},
                     {"driver", num(my[d.name])},
                     {"cohort_best", b == best_kp.end() ? json(nullptr) : num(b->second)},
                     {"recommended", rec.count(d.name) ? num(rec[d.name]) : json(nullptr)}});
    }
    // Indicators: the driver's median against the best trip's values.
    json ind = json::object();
    {
      auto st = db.prepare(
          "SELECT s.f_cmax_kn, s.w_t_kwh, s.t_r_s, s.trip_id FROM current_scene_results s "
          "JOIN trips t ON t.id = s.trip_id WHERE s.scene_id = ?1 AND (t.driver_id = ?2 OR "
          "s.trip_id = ?3)");
      st.bind(1, scene_id).bind(2, driver_id).bind(3, best_trip.value_or(-1));
      std::vector<double> f, e, tr;
      json bf = nullptr, be = nullptr, bt = nullptr;
      while (st.step()) {
        if (best_trip && st.int64(3) == *best_trip) {
          bf = column_json(st, 0);
          be = column_json(st, 1);
          bt = column_json(st, 2);
        }
        // (the best trip may be the driver's own: then it counts in both)
        if (!st.is_null(0)) f.push_back(st.real(0));
        if (!st.is_null(1)) e.push_back(st.real(1));
        if (!st.is_null(2)) tr.push_back(st.real(2));
      }
      ind["f_cmax_kn"] = {{"driver", num(median(f))}, {"cohort_best", bf}};
      ind["w_t_kwh"] = {{"driver", num(median(e))}, {"cohort_best", be}};
      ind["t_r_s"] = {{"driver", num(median(tr))}, {"cohort_best", bt}};
    }
    scenes.push_back({{"scene_id", scene_id},
                      {"trips", list.size()},
                      {"train_class", train_class.empty() ? json(nullptr) : json(train_class)},
                      {"key_points", kps},
                      {"indicators", ind},
                      {"recommendation", rec_run ? recommendation_json(*rec_run) : json(nullptr)}});
    if (!rec.empty()) advice.push_back(recommendation_advice(scene_id, train_class, rec, my));

    // Advice from the numbers (docs/api.md "Feedback advice").
    const std::size_t advice_before = advice.size();
    auto has = [&](const char* n) { return std::isfinite(my[n]) && best_kp.count(n); };
    if (has("v_C") && best_kp["v_C"] - my["v_C"] >= 3.0)
      advice.push_back("On " + scene_id + ", release at about " + fmt(best_kp["v_C"]) +
                       " km/h instead of " + fmt(my["v_C"]) +
                       " km/h: a higher release speed leaves time to recharge and keeps "
                       "the train stretched.");
    if (std::isfinite(my["v_C"]) && my["v_C"] < 30.0)
      advice.push_back("On " + scene_id + ", your median release speed " + fmt(my["v_C"]) +
                       " km/h is below the 30 km/h heavy-haul minimum.");
    if (has("N_C1C2") && my["N_C1C2"] - best_kp["N_C1C2"] >= 0.1)
      advice.push_back("On " + scene_id + ", hold electric braking near " +
                       fmt(100 * best_kp["N_C1C2"]) + " % around the release instead of " +
                       fmt(100 * my["N_C1C2"]) + " %.");
    if (std::isfinite(my["reduction"]) && my["reduction"] > 70.0)
      advice.push_back("On " + scene_id + ", your median initial reduction is " +
                       fmt(my["reduction"]) + " kPa; 50 kPa is the preferred reduction.");
    if (has("release_to_next") && best_kp["release_to_next"] - my["release_to_next"] >= 20.0)
      advice.push_back("On " + scene_id + ", wait longer between release and the next "
                       "application (best trips: " + fmt(best_kp["release_to_next"]) +
                       " s, yours: " + fmt(my["release_to_next"]) +
                       " s) so the auxiliary reservoirs are recharged.");
    // Nothing to correct: say so, with the numbers it rests on.
    if (advice.size() == advice_before && std::isfinite(my["v_C"])) {
      std::string a = "On " + scene_id +
                      ", your key points are on a par with the best trips of the cohort: "
                      "median release speed " + fmt(my["v_C"]) + " km/h";
      if (best_kp.count("v_C")) a += " (best trip " + fmt(best_kp["v_C"]) + " km/h)";
      if (std::isfinite(my["N_C1C2"])) {
        a += ", electric braking around the release " + fmt(100 * my["N_C1C2"]) + " %";
        if (best_kp.count("N_C1C2")) a += " (best trip " + fmt(100 * best_kp["N_C1C2"]) + " %)";
      }
      advice.push_back(a + ". Keep it.");
    }
  }
  out["scenes"] = scenes;

  // Rule breaks that cost most: count, and the score difference between the
  // driver's trips without and with the rule broken (>= 0; null if every trip broke it).
  json tops = json::array();
  {
    auto st = db.prepare(
        "WITH ts AS (SELECT trip_id, AVG(total) AS score FROM current_scores WHERE profile = ?2 "
        "GROUP BY trip_id), mine AS (SELECT t.id AS trip_id, ts.score FROM trips t LEFT JOIN ts "
        "ON ts.trip_id = t.id WHERE t.driver_id = ?1), broke AS (SELECT v.rule_id, v.trip_id, "
        "COUNT(*) AS n FROM current_rule_violations v JOIN mine ON mine.trip_id = v.trip_id "
        "GROUP BY v.rule_id, v.trip_id) "
        "SELECT b.rule_id, SUM(b.n), AVG(m.score), "
        "(SELECT AVG(m2.score) FROM mine m2 WHERE m2.trip_id NOT IN "
        "(SELECT trip_id FROM broke b2 WHERE b2.rule_id = b.rule_id)) "
        "FROM broke b JOIN mine m ON m.trip_id = b.trip_id GROUP BY b.rule_id");
    st.bind(1, driver_id).bind(2, profile);
    struct Top {
      std::string rule;
      std::int64_t count;
      double cost;
    };
    std::vector<Top> v;
    while (st.step()) {
      double cost = (!st.is_null(2) && !st.is_null(3)) ? std::max(0.0, st.real(3) - st.real(2))
                                                       : NAN;
      v.push_back({st.text(0), st.int64(1), cost});
    }
    std::sort(v.begin(), v.end(), [](const Top& a, const Top& b) {
      double ca = std::isfinite(a.cost) ? a.cost : -1, cb = std::isfinite(b.cost) ? b.cost : -1;
      return ca != cb ? ca > cb : a.count != b.count ? a.count > b.count : a.rule < b.rule;
    });
    for (const Top& t : v) {
      auto ex = db.prepare(
          "SELECT v.trip_id, v.t_s, v.km_post_m, v.value, v.\"limit\", v.message FROM "
          "current_rule_violations v JOIN trips t ON t.id = v.trip_id WHERE t.driver_id = ?1 AND "
          "v.rule_id = ?2 ORDER BY t.start_ms DESC, v.seq LIMIT 1");
      ex.bind(1, driver_id).bind(2, t.rule);
      json example = nullptr;
      if (ex.step())
        example = {{"trip_id", ex.int64(0)}, {"t_s", column_json(ex, 1)},
                   {"km_post_m", column_json(ex, 2)}, {"value", column_json(ex, 3)},
                   {"limit", column_json(ex, 4)}, {"message", ex.text(5)}};
      tops.push_back({{"rule_id", t.rule}, {"count", t.count}, {"score_cost", num(t.cost)},
                      {"example", example}});
      if (tops.size() >= 10) break;
    }
  }
  out["top_violations"] = tops;
  if (!tops.empty()) {
    const json& t = tops.front();
    advice.push_back("Most costly rule break: " + t["rule_id"].get<std::string>() + " (" +
                     std::to_string(t["count"].get<std::int64_t>()) + " times)" +
                     (t["example"].is_object() ? ", e.g. " + t["example"]["message"].get<std::string>()
                                               : std::string()) +
                     ".");
  }
  out["advice"] = advice;
  return out;
}

}  // namespace

void register_driver_routes(Router& r, const ApiContext& ctx) {
  const ApiContext* c = &ctx;
  auto cache = std::make_shared<ResponseCache>();
  r.add({"GET", "/api/v1/drivers", Role::Driver, [c](const ApiRequest& req) {
           auto& db = c->reader();
           ReadSnapshot snap(db);
           return json_response(drivers_list(db, profile_param(req, db), req.who));
         }});
  r.add({"GET", "/api/v1/drivers/{id}/feedback", Role::Driver, [c, cache](const ApiRequest& req) {
           const std::string id = req.params.at("id");
           require_driver_access(req.who, id);
           auto& db = c->reader();
           ReadSnapshot snap(db);
           const std::string profile = profile_param(req, db);
           return cache->get_or_compute(projection_generation(db), id + "\n" + profile, [&] {
             return json_response(feedback(db, id, profile));
           });
         }});
}

}  // namespace ltd::http
