// Reconstructed series and force profiles from current_scene_series (schema/0003).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <string_view>
#include <vector>

#include "service/http/api_util.h"
#include "service/http/context.h"

namespace ltd::http {

using nlohmann::json;

namespace {

// The number array `key` of a scene-series document as the batch writes it
// (a flat object of arrays of numbers or null, service/store/analysis_store):
// parsed in place, NaN for null; nullopt when the text has another shape (the
// caller then falls back to a full JSON parse). Parsing the whole document
// with nlohmann::json was a third of the cost of an uncached /series.
std::optional<std::vector<double>> number_array(std::string_view j, std::string_view key) {
  std::string quoted(1, '"');
  quoted.append(key);
  quoted.push_back('"');
  std::size_t i = j.find(quoted);
  if (i == std::string_view::npos) return std::nullopt;
  i += quoted.size();
  auto ws = [&] {
    while (i < j.size() && (j[i] == ' ' || j[i] == '\n' || j[i] == '\t' || j[i] == '\r')) ++i;
  };
  ws();
  if (i >= j.size() || j[i] != ':') return std::nullopt;
  ++i;
  ws();
  if (i >= j.size() || j[i] != '[') return std::nullopt;
  ++i;
  std::vector<double> out;
  ws();
  if (i < j.size() && j[i] == ']') return out;
  while (i < j.size()) {
    ws();
    if (j.compare(i, 4, "null") == 0) {
      out.push_back(NAN);
      i += 4;
    } else {
      double v = 0;
      auto [p, ec] = std::from_chars(j.data() + i, j.data() + j.size(), v);
      if (ec != std::errc()) return std::nullopt;
      out.push_back(v);
      i = static_cast<std::size_t>(p - j.data());
    }
    ws();
    if (i < j.size() && j[i] == ',') {
      ++i;
      continue;
    }
    if (i < j.size() && j[i] == ']') return out;
    return std::nullopt;
  }
  return std::nullopt;
}

std::vector<double> json_numbers(const json& s, const char* key, std::size_t n) {
  std::vector<double> out(n, NAN);
  if (!s.contains(key) || !s[key].is_array()) return out;
  const json& a = s[key];
  for (std::size_t i = 0; i < n && i < a.size(); ++i)
    if (a[i].is_number()) out[i] = a[i].get<double>();
  return out;
}

}  // namespace

void reconstructed_at(store::Connection& db, std::int64_t trip_id, const std::vector<double>& t_s,
                      std::vector<double>& speed, std::vector<double>& max_tensile,
                      std::vector<double>& max_compressive) {
  struct Sample {
    double t, v, ft, fc;
  };
  std::vector<Sample> samples;
  auto st = db.prepare("SELECT series FROM current_scene_series WHERE trip_id = ?1");
  st.bind(1, trip_id);
  while (st.step()) {
    const std::string text = st.text(0);
    auto t = number_array(text, "t_s");
    auto v = number_array(text, "speed_kmh");
    auto ft = number_array(text, "max_tensile_kn");
    auto fc = number_array(text, "max_compressive_kn");
    if (!t || !v || !ft || !fc) {
      json s = json::parse(text, nullptr, false);
      if (!s.is_object() || !s.contains("t_s") || !s["t_s"].is_array()) continue;
      const std::size_t n = s["t_s"].size();
      t = json_numbers(s, "t_s", n);
      v = json_numbers(s, "speed_kmh", n);
      ft = json_numbers(s, "max_tensile_kn", n);
      fc = json_numbers(s, "max_compressive_kn", n);
    }
    auto at = [](const std::vector<double>& a, std::size_t i) { return i < a.size() ? a[i] : NAN; };
    for (std::size_t i = 0; i < t->size(); ++i)
      if (std::isfinite((*t)[i])) samples.push_back({(*t)[i], at(*v, i), at(*ft, i), at(*fc, i)});
  }
  speed.assign(t_s.size(), NAN);
  max_tensile.assign(t_s.size(), NAN);
  max_compressive.assign(t_s.size(), NAN);
  if (samples.empty()) return;
  std::sort(samples.begin(), samples.end(), [](const Sample& a, const Sample& b) { return a.t < b.t; });
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    const double t = t_s[i];
    if (!std::isfinite(t)) continue;
    auto it = std::lower_bound(samples.begin(), samples.end(), t,
                               [](const Sample& s, double x) { return s.t < x; });
    const Sample* best = nullptr;
    if (it != samples.end()) best = &*it;
    if (it != samples.begin() && (!best || t - std::prev(it)->t < best->t - t)) best = &*std::prev(it);
    if (!best || std::abs(best->t - t) > 1.0) continue;  // outside every reconstructed scene
    speed[i] = best->v;
    max_tensile[i] = best->ft;
    max_compressive[i] = best->fc;
  }
}

json trip_force_profiles(store::Connection& db, std::int64_t trip_id) {
  json scenes = json::array();
  auto st = db.prepare(
      "SELECT scene_id, worst FROM current_scene_series WHERE trip_id = ?1 AND worst IS NOT NULL "
      "ORDER BY scene_id");
  st.bind(1, trip_id);
  while (st.step()) {
    json w = json::parse(st.text(1), nullptr, false);
    if (!w.is_object()) continue;
    w["scene_id"] = st.text(0);
    scenes.push_back(std::move(w));
  }
  return scenes;
}

}  // namespace ltd::http
