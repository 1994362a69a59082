// `ltdscore analyze TRIP_ID --db DB [--json] [--line NAME] [--formation F] [--compute]`:
// one trip's full analysis, from the current projection when it has the trip,
// else computed on the fly (nothing stored). The output says which.
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "service/cli/command.h"
#include "service/store/analysis_store.h"
#include "service/store/checks_config.h"
#include "service/store/store.h"

namespace {

struct Opts {
  std::int64_t trip_id = 0;
  std::string db, line, formation, checks;
  bool json = false, compute = false;
};

std::string num(const nlohmann::json& j, const char* unit) {
  if (!j.is_number()) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.1f %s", j.get<double>(), unit);
  return buf;
}

void print_text(const nlohmann::json& out) {
  std::cout << "trip " << out["trip_id"] << ": " << out["status"].get<std::string>() << " ("
            << out["source"].get<std::string>();
  if (out["run_id"].is_number()) std::cout << ", run " << out["run_id"];
  std::cout << ")\n";
  if (out["status"] != "ok") {
    std::cout << "error: " << out["error"].get<std::string>() << "\n";
    return;
  }
  const nlohmann::json& a = out["analysis"];
  std::cout << "train class " << a["train_class"].get<std::string>();
  if (a.contains("train") && a["train"].is_object())
    std::cout << " (" << a["train"]["class"].get<std::string>() << ": "
              << a["train"]["basis"].get<std::string>() << ")";
  std::cout << ", " << a["timeline"]["applications"].size() << " air brake applications, "
            << a["violations"].size() << " rule violations\n";
  if (a.contains("forces") && !a["forces"].value("available", true))
    std::cout << "forces: not available (" << a["forces"]["reason"].get<std::string>() << ")\n";
  if (a.contains("timeline") && a["timeline"].contains("standstill_tests"))
    for (const auto& t : a["timeline"]["standstill_tests"])
      std::cout << "standstill test at " << num(t["t_s"], "s") << ": " << t["kind"].get<std::string>()
                << ", " << num(t["reduction_kpa"], "kPa") << " held " << num(t["held_s"], "s")
                << "\n";
  if (a.contains("cycles"))
    for (const auto& c : a["cycles"])
      std::cout << "cycle (whole trip): B " << num(c["B"]["speed_kmh"], "km/h") << " at "
                << num(c["B"]["km_post_m"], "m") << ", reduction " << num(c["reduction_kpa"], "kPa")
                << ", C " << num(c["C"]["speed_kmh"], "km/h") << "\n";
  for (const auto& s : a["scenes"]) {
    const auto& ind = s["indicators"];
    std::cout << "scene " << s["scene"]["id"].get<std::string>() << ": "
              << s["cycles"].size() << " cycles, F_cmax " << num(ind["f_cmax_kn"], "kN")
              << ", W_t " << num(ind["w_t_kwh"], "kWh") << ", T_r " << num(ind["t_r_s"], "s")
              << ", omega_m " << ind["omega_m"] << "\n";
  }
  if (a.contains("checks"))
    for (const auto& c : a["checks"])
      if (c["status"] == "fired")
        std::cout << "check " << c["id"].get<std::string>() << " " << c["item"].get<std::string>()
                  << ": fired " << c["hits"].size() << "x, first: "
                  << c["hits"][0]["message_zh"].get<std::string>() << "\n";
  for (const auto& v : a["violations"])
    std::cout << "violation " << v["rule"].get<std::string>() << ": "
              << v["message"].get<std::string>() << "\n";
}

int run(const Opts& o) {
  using namespace ltd::store;
  Store store(o.db, Store::Mode::kMustExist);
  nlohmann::json out;
  out["trip_id"] = o.trip_id;
  std::optional<CurrentAnalysis> cur;
  ltd::analysis::AnalysisOptions options;
  if (!o.checks.empty()) {
    try {
      load_checks_config(o.checks, options.rules, options.checks);
    } catch (const ChecksConfigError& e) {
      std::cerr << "ltdscore analyze: error: " << e.what() << "\n";
      return ltd::cli::kExitUsage;
    }
  }
  if (!o.compute && o.line.empty() && o.formation.empty() && o.checks.empty())
    cur = current_analysis(store.db(), o.trip_id);
  if (cur) {
    out["source"] = "projection";
    out["stored"] = true;
    out["run_id"] = cur->run_id;
    out["parameter_hash"] = cur->parameter_hash;
    out["status"] = cur->status;
    out["error"] = cur->error.empty() ? nlohmann::json(nullptr) : nlohmann::json(cur->error);
    out["analysis"] = cur->analysis;
  } else {
    TripContextOptions ctx;
    ctx.line_name = o.line;
    ctx.formation = o.formation;
    Statement st = store.db().prepare("SELECT 1 FROM trips WHERE id = ?1");
    st.bind(1, o.trip_id);
    if (!st.step()) {
      std::cerr << "ltdscore analyze: error: no trip " << o.trip_id << " in " << o.db << "\n";
      return ltd::cli::kExitFailure;
    }
    TripOutcome r = analyze_stored_trip(store.db(), o.trip_id, ctx, options);
    out["source"] = "computed";
    out["stored"] = false;
    out["run_id"] = nullptr;
    out["status"] = r.ok ? "ok" : r.quarantine.empty() ? "failed" : "quarantined";
    out["error"] = r.ok ? nlohmann::json(nullptr) : nlohmann::json(r.error);
    out["line"] = r.line_name.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.line_name);
    out["consist_source"] = r.consist_source;
    out["analysis"] = r.analysis_json.empty() ? nlohmann::json(nullptr)
                                              : nlohmann::json::parse(r.analysis_json);
  }
  if (o.json)
    std::cout << out.dump() << "\n";
  else
    print_text(out);
  return out["status"] == "ok" ? ltd::cli::kExitOk : ltd::cli::kExitPartial;
}

ltd::cli::Command reg{
    "analyze", "Print one trip's analysis (stored projection, else computed on the fly)",
    [](CLI::App& app) {
      auto o = std::make_shared<Opts>();
      app.add_option("trip_id", o->trip_id, "Trip id (see `ltdscore trips`)")->required();
      app.add_option("--db", o->db, "Store file")->required();
      app.add_flag("--json", o->json, "JSON on stdout: {source, stored, run_id, status, "
                                      "error, analysis}");
      app.add_flag("--compute", o->compute, "Compute even when a current analysis is stored");
      app.add_option("--line", o->line, "Line profile name (implies --compute)");
      app.add_option("--formation", o->formation, "Formation (implies --compute)");
      app.add_option("--checks", o->checks,
                     "Checks config: thresholds and depot tables (implies --compute; docs/checks.md)");
      app.footer("source = \"projection\" (the trip's row of current_trip_analyses) or "
                 "\"computed\" (not stored). Exit 0 ok, 1 the trip's analysis failed, 3 no "
                 "such trip / store failure.");
      return [o]() { return run(*o); };
    }};

}  // namespace
