#include "service/store/checks_store.h"

#include <algorithm>
#include <map>
#include <set>

#include "engine/analysis/checks.h"

namespace ltd::store {
namespace {

using nlohmann::json;

json real_or_null(const Statement& st, int c) {
  return st.is_null(c) ? json() : json(st.real(c));
}
json text_or_null(const Statement& st, int c) {
  return st.is_null(c) ? json() : json(st.text(c));
}

// The catalogue's facts of an item id; an id this binary does not know (an
// older run's) keeps its id as its name.
json item_facts(const std::string& id) {
  const analysis::CheckItem* i = analysis::find_check(id);
  if (!i) return {{"id", id}, {"item", id}, {"name_en", id}, {"group", nullptr}, {"judged", true},
                  {"rule_zh", nullptr}, {"rule_en", nullptr}};
  return {{"id", i->id},       {"item", i->item},         {"name_en", i->name_en},
          {"group", i->group}, {"judged", i->judged},     {"source", i->source},
          {"rule_zh", i->rule_zh}, {"rule_en", i->rule_en}};
}

// Catalogue position of an id (unknown ids last, by id).
std::size_t catalogue_index(const std::string& id) {
  const auto& cat = analysis::check_catalogue();
  for (std::size_t i = 0; i < cat.size(); ++i)
    if (id == cat[i].id) return i;
  return cat.size();
}

constexpr const char* kPeriodWhere = "(?1 IS NULL OR start_ms >= ?1) AND (?2 IS NULL OR start_ms < ?2)";

}  // namespace

const char* const kPeriodHitsSql =
    "SELECT h.trip_id, h.driver_id, t.driver_name, h.start_ms, t.train_number, h.check_id, "
    "h.seq, h.t_s, h.km_post_m, h.value, h.\"limit\", h.unit, h.message_zh, h.message_en "
    "FROM current_check_hits h JOIN trips t ON t.id = h.trip_id "
    "WHERE (?1 IS NULL OR h.start_ms >= ?1) AND (?2 IS NULL OR h.start_ms < ?2) "
    "ORDER BY h.start_ms, h.trip_id, h.t_s, h.check_id, h.seq";

const char* const kPeriodCountsSql =
    "SELECT r.driver_id, MAX(t.driver_name), r.check_id, COUNT(*), SUM(r.hits) "
    "FROM current_check_results r JOIN trips t ON t.id = r.trip_id "
    "WHERE r.status = 'fired' AND (?1 IS NULL OR r.start_ms >= ?1) AND (?2 IS NULL OR r.start_ms < ?2) "
    "GROUP BY r.driver_id, r.check_id ORDER BY r.driver_id, r.check_id";

void bind_period(Statement& st, const Period& p) {
  if (p.from_ms)
    st.bind(1, *p.from_ms);
  else
    st.bind_null(1);
  if (p.to_ms)
    st.bind(2, *p.to_ms);
  else
    st.bind_null(2);
}

json trip_checks(Connection& db, std::int64_t trip_id) {
  json out = {{"trip_id", trip_id}};
  std::map<std::string, json> hits;
  {
    Statement h = db.prepare(
        "SELECT check_id, seq, row_index, t_s, km_post_m, value, \"limit\", unit, \"values\", "
        "message_zh, message_en, scene_id FROM current_check_hits WHERE trip_id = ?1 "
        "ORDER BY check_id, seq");
    h.bind(1, trip_id);
    while (h.step()) {
      json x = {{"seq", h.int64(1)},
                {"row", h.is_null(2) ? json() : json(h.int64(2))},
                {"t_s", real_or_null(h, 3)},
                {"km_post_m", real_or_null(h, 4)},
                {"value", real_or_null(h, 5)},
                {"limit", real_or_null(h, 6)},
                {"unit", text_or_null(h, 7)},
                {"values", json::parse(h.text(8))},
                {"message_zh", h.text(9)},
                {"message_en", h.text(10)},
                {"scene_id", text_or_null(h, 11)}};
      hits[h.text(0)].push_back(std::move(x));
    }
  }
  Statement r = db.prepare(
      "SELECT check_id, status, reason FROM current_check_results WHERE trip_id = ?1");
  r.bind(1, trip_id);
  std::vector<json> items;
  while (r.step()) {
    json i = item_facts(r.text(0));
    i["status"] = r.text(1);
    i["reason"] = text_or_null(r, 2);
    auto it = hits.find(r.text(0));
    i["hits"] = it == hits.end() ? json::array() : it->second;
    items.push_back(std::move(i));
  }
  std::stable_sort(items.begin(), items.end(), [](const json& a, const json& b) {
    return catalogue_index(a["id"]) < catalogue_index(b["id"]);
  });
  out["analysed"] = !items.empty();
  out["checks"] = items;
  return out;
}

json driver_check_counts(Connection& db, const std::string& driver_id, const Period& period) {
  json out = {{"driver_id", driver_id}};
  {
    Statement n = db.prepare(std::string("SELECT COUNT(DISTINCT trip_id) FROM current_check_results "
                                         "WHERE driver_id = ?3 AND ") + kPeriodWhere);
    bind_period(n, period);
    n.bind(3, driver_id);
    n.step();
    out["trips"] = n.int64(0);
  }
  std::map<std::string, json> items;
  Statement st = db.prepare(std::string("SELECT check_id, status, COUNT(*), SUM(hits) FROM "
                                        "current_check_results WHERE driver_id = ?3 AND ") +
                            kPeriodWhere + " GROUP BY check_id, status");
  bind_period(st, period);
  st.bind(3, driver_id);
  std::map<std::string, std::int64_t> evaluated;
  while (st.step()) {
    const std::string id = st.text(0), status = st.text(1);
    if (status != "skipped") evaluated[id] += st.int64(2);
    if (status != "fired") continue;
    json i = item_facts(id);
    i["fired_trips"] = st.int64(2);
    i["hits"] = st.int64(3);
    i["trips"] = json::array();
    items[id] = std::move(i);
  }
  // The trips of each fired item, with its first hit there.
  Statement t = db.prepare(std::string("SELECT h.check_id, h.trip_id, h.start_ms, COUNT(*), "
                                       "MIN(h.seq), h.t_s, h.km_post_m, h.message_zh, h.message_en "
                                       "FROM current_check_hits h WHERE h.driver_id = ?3 AND ") +
                           "(?1 IS NULL OR h.start_ms >= ?1) AND (?2 IS NULL OR h.start_ms < ?2) "
                           "GROUP BY h.check_id, h.trip_id ORDER BY h.start_ms DESC, h.trip_id DESC");
  bind_period(t, period);
  t.bind(3, driver_id);
  while (t.step()) {
    auto it = items.find(t.text(0));
    if (it == items.end()) continue;
    it->second["trips"].push_back({{"trip_id", t.int64(1)},
                                   {"start_ms", t.int64(2)},
                                   {"hits", t.int64(3)},
                                   {"t_s", real_or_null(t, 5)},
                                   {"km_post_m", real_or_null(t, 6)},
                                   {"message_zh", t.text(7)},
                                   {"message_en", t.text(8)}});
  }
  std::vector<json> list;
  for (auto& [id, i] : items) {
    i["evaluated_trips"] = evaluated[id];
    list.push_back(std::move(i));
  }
  std::stable_sort(list.begin(), list.end(), [](const json& a, const json& b) {
    const auto ha = a["hits"].get<std::int64_t>(), hb = b["hits"].get<std::int64_t>();
    if (ha != hb) return ha > hb;
    return catalogue_index(a["id"]) < catalogue_index(b["id"]);
  });
  out["items"] = list;
  return out;
}

json fleet_check_counts(Connection& db, const Period& period) {
  json out = json::object();
  {
    Statement n = db.prepare(std::string("SELECT COUNT(DISTINCT trip_id) FROM current_check_results "
                                         "WHERE ") + kPeriodWhere);
    bind_period(n, period);
    n.step();
    out["trips"] = n.int64(0);
  }
  std::map<std::string, json> by_item;
  for (const analysis::CheckItem& c : analysis::check_catalogue()) {
    json i = item_facts(c.id);
    i["fired_trips"] = 0;
    i["hits"] = 0;
    i["evaluated_trips"] = 0;
    i["by_driver"] = json::object();
    by_item[c.id] = std::move(i);
  }
  std::set<std::string> drivers;
  Statement st = db.prepare(std::string("SELECT check_id, driver_id, status, COUNT(*), SUM(hits) FROM "
                                        "current_check_results WHERE ") + kPeriodWhere +
                            " GROUP BY check_id, driver_id, status");
  bind_period(st, period);
  while (st.step()) {
    const std::string id = st.text(0);
    const std::string driver = st.is_null(1) ? "" : st.text(1);
    const std::string status = st.text(2);
    if (!by_item.count(id)) {
      json i = item_facts(id);
      i["fired_trips"] = 0;
      i["hits"] = 0;
      i["evaluated_trips"] = 0;
      i["by_driver"] = json::object();
      by_item[id] = std::move(i);
    }
    json& i = by_item[id];
    drivers.insert(driver);
    if (status != "skipped") i["evaluated_trips"] = i["evaluated_trips"].get<std::int64_t>() + st.int64(3);
    if (status != "fired") continue;
    i["fired_trips"] = i["fired_trips"].get<std::int64_t>() + st.int64(3);
    i["hits"] = i["hits"].get<std::int64_t>() + st.int64(4);
    i["by_driver"][driver] = {{"trips", st.int64(3)}, {"hits", st.int64(4)}};
  }
  std::vector<json> list;
  for (auto& [id, i] : by_item) list.push_back(std::move(i));
  std::stable_sort(list.begin(), list.end(), [](const json& a, const json& b) {
    return catalogue_index(a["id"]) < catalogue_index(b["id"]);
  });
  out["drivers"] = drivers;
  out["items"] = list;
  return out;
}

}  // namespace ltd::store
