#include "service/store/checks_config.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace ltd::store {
namespace {

[[noreturn]] void fail(const std::string& file, const std::string& where, const std::string& why) {
  throw ChecksConfigError(file + ": " + where + ": " + why);
}

double finite_number(const nlohmann::json& v, const std::string& file, const std::string& where) {
  if (!v.is_number()) fail(file, where, "must be a number, not " + std::string(v.type_name()));
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(file, where, "must be finite");
  return d;
}

}  // namespace

void apply_checks_config(std::string_view text, const std::string& file,
                         analysis::RuleOptions& rules, analysis::CheckOptions& checks) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    fail(file, "byte " + std::to_string(e.byte), "not JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object()) fail(file, "top level", "must be an object");
  // Validate into copies: a refused file changes nothing.
  analysis::RuleOptions ro = rules;
  analysis::CheckOptions co = checks;
  for (const auto& [key, value] : j.items()) {
    if (key == "thresholds") {
      if (!value.is_object()) fail(file, "thresholds", "must be an object of name: number");
      auto table = analysis::check_option_table(ro, co);
      for (const auto& [key_name, v] : value.items()) {
        // A named copy: clang 14 cannot capture a structured binding in a lambda.
        const std::string& name = key_name;
        const std::string where = "thresholds." + name;
        auto it = std::find_if(table.begin(), table.end(),
                               [&](const analysis::NamedOption& n) { return name == n.name; });
        if (it == table.end()) fail(file, where, "unknown threshold (docs/checks.md lists them)");
        const double d = finite_number(v, file, where);
        if (d < 0) fail(file, where, "must be >= 0");
        *it->value = d;
      }
    } else if (key == "depot_stations") {
      if (!value.is_array()) fail(file, key, "must be an array of station numbers or names");
      std::vector<std::string> st;
      for (std::size_t i = 0; i < value.size(); ++i) {
        const auto& v = value[i];
        const std::string where = key + "[" + std::to_string(i) + "]";
        if (v.is_string() && !v.get<std::string>().empty())
          st.push_back(v.get<std::string>());
        else if (v.is_number_integer())
          st.push_back(std::to_string(v.get<std::int64_t>()));
        else
          fail(file, where, "must be a non-empty string or an integer");
      }
      co.depot_stations = std::move(st);
    } else if (key == "neutral_sections") {
      if (!value.is_array()) fail(file, key, "must be an array of {km_post_m, min_speed_kmh, name}");
      std::vector<analysis::NeutralSection> ns;
      for (std::size_t i = 0; i < value.size(); ++i) {
        const auto& v = value[i];
        const std::string where = key + "[" + std::to_string(i) + "]";
        if (!v.is_object()) fail(file, where, "must be an object");
        analysis::NeutralSection n;
        for (const auto& [k, x] : v.items()) {
          if (k == "km_post_m")
            n.km_post_m = finite_number(x, file, where + ".km_post_m");
          else if (k == "min_speed_kmh")
            n.min_speed_kmh = finite_number(x, file, where + ".min_speed_kmh");
          else if (k == "name") {
            if (!x.is_string()) fail(file, where + ".name", "must be a string");
            n.name = x.get<std::string>();
          } else
            fail(file, where + "." + k, "unknown key (km_post_m, min_speed_kmh, name)");
        }
        if (std::isnan(n.km_post_m)) fail(file, where, "km_post_m is required");
        if (std::isnan(n.min_speed_kmh) || n.min_speed_kmh <= 0 || n.min_speed_kmh > 400)
          fail(file, where, "min_speed_kmh is required, in (0, 400]");
        ns.push_back(std::move(n));
      }
      co.neutral_sections = std::move(ns);
    } else if (key == "comment") {
      // free text for the depot
    } else {
      fail(file, key, "unknown key (thresholds, depot_stations, neutral_sections, comment)");
    }
  }
  rules = ro;
  checks = co;
}

void load_checks_config(const std::string& path, analysis::RuleOptions& rules,
                        analysis::CheckOptions& checks) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ChecksConfigError(path + ": cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  apply_checks_config(ss.str(), path, rules, checks);
}

}  // namespace ltd::store
