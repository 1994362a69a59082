// `ltdscore score --db DB [--jobs N] [--since DATE] [--rebuild] [--shard I/N]
// [--line NAME] [--formation F] [--profile FILE] [--refresh-only] [--json]`:
// the nightly batch (service/store/scoring_batch.h, docs/store.md "Projections").
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <tuple>
#include <string>
#include <vector>

#include "engine/consist.h"
#include "service/cli/command.h"
#include "service/store/line_inference.h"
#include "service/store/checks_config.h"
#include "service/store/scoring_batch.h"
#include "service/store/text_parse.h"

#ifndef LTD_VERSION
#define LTD_VERSION "dev"
#endif

namespace {

struct Opts {
  std::string db, since, shard, line, formation, checks;
  std::vector<std::string> profiles;
  int jobs = 1;
  bool rebuild = false, refresh_only = false, json = false, quiet = false;
  bool infer_lines = false;
  std::int64_t reinfer_after = 4;
  std::int64_t stop_after = 0;
  int trip_delay_ms = 0;
};

nlohmann::json summary_json(const ltd::store::BatchSummary& s) {
  nlohmann::json failures = nlohmann::json::array();
  for (const auto& [id, err] : s.failures) failures.push_back({{"trip_id", id}, {"error", err}});
  nlohmann::json quarantined = nlohmann::json::array();
  for (const auto& [id, why] : s.quarantined)
    quarantined.push_back({{"trip_id", id}, {"reasons", why}});
  const auto& t = s.timings;
  return {{"run_id", s.run_id ? nlohmann::json(*s.run_id) : nlohmann::json(nullptr)},
          {"resumed", s.resumed},
          {"parameter_hash", s.parameter_hash},
          {"shard", s.shard.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.shard)},
          {"complete", s.complete},
          {"trips_total", s.trips_total},
          {"trips_done", s.trips_done},
          {"trips_ok", s.trips_ok},
          {"trips_without_line", s.trips_without_line},
          {"trips_failed", s.trips_failed},
          {"run_trips_failed", s.run_trips_failed},
          {"abandoned_runs", s.abandoned_runs},
          {"failures", failures},
          {"trips_quarantined", s.trips_quarantined},
          {"quarantined", quarantined},
          {"refresh",
           {{"refreshed", s.refreshed},
            {"refresh_id", s.refreshed ? nlohmann::json(s.refresh_id) : nlohmann::json(nullptr)},
            {"scores", s.scores},
            {"profiles", s.profiles}}},
          {"trips_per_min", s.trips_per_min()},
          {"timings_s",
           {{"wall", t.wall_s},
            {"load", t.load_s},
            {"context", t.context_s},
            {"analysis", t.analysis_s},
            {"reconstruction", t.reconstruction_s},
            {"serialize", t.serialize_s},
            {"write", t.write_s},
            {"refresh", t.refresh_s}}}};
}

int run(const Opts& o) {
  using namespace ltd::store;
  BatchOptions b;
  b.jobs = o.jobs;
  b.rebuild = o.rebuild;
  b.refresh_only = o.refresh_only;
  b.engine_version = LTD_VERSION;  // the API's rescore passes the same (one parameter hash)
  b.context.line_name = o.line;
  b.context.formation = o.formation;
  b.stop_after = o.stop_after;
  b.trip_delay_ms = o.trip_delay_ms;
  if (!o.since.empty()) {
    if (!ltd::store::parse_iso_date_ms(o.since)) {
      std::cerr << "ltdscore score: error: --since must be an existing date YYYY-MM-DD, got \""
                << o.since
                << "\"\n";
      return ltd::cli::kExitUsage;
    }
    b.since = o.since;
  }
  try {
    if (!o.shard.empty()) std::tie(b.shard_index, b.shard_count) = parse_shard(o.shard);
    if (!o.checks.empty())
      load_checks_config(o.checks, b.analysis.rules, b.analysis.checks);
    // Refused before any trip is loaded (the whole-train limits, docs/scenario.md "Limits").
    if (!o.formation.empty())
      (void)ltd::engine::parse_formation(o.formation, ltd::engine::Catalogue::builtin());
    for (const std::string& f : o.profiles) {
      std::ifstream in(f, std::ios::binary);
      if (!in) throw std::invalid_argument("cannot read profile file " + f);
      std::ostringstream ss;
      ss << in.rdbuf();
      nlohmann::json doc;
      try {
        doc = nlohmann::json::parse(ss.str());
      } catch (const nlohmann::json::parse_error& e) {  // it said only "parse error at line 1"
        throw std::invalid_argument(f + ": not valid JSON: " + e.what());
      }
      try {
        b.custom_profiles.push_back(ltd::analysis::ScoreProfile::from_json(doc));
      } catch (const std::exception& e) {
        throw std::invalid_argument(f + ": " + e.what());
      }
      const std::string& n = b.custom_profiles.back().name;
      if (n.empty() || n == "safety_first" || n == "energy_first")
        throw std::invalid_argument(f + ": profile needs a \"name\" other than the built-ins");
    }
  } catch (const std::exception& e) {  // invalid_argument, json parse_error, FormationError
    std::cerr << "ltdscore score: error: " << e.what() << "\n";
    return ltd::cli::kExitUsage;
  }
  if (!o.quiet) {
    b.progress = [last = -1.0](std::int64_t done, std::int64_t total, std::int64_t failed,
                               double wall) mutable {
      if (done < total && wall - last < 1.0) return;
      last = wall;
      const double rate = wall > 0 ? done / wall : 0;  // includes resumed trips: a floor
      const double eta = rate > 0 ? (total - done) / rate : 0;
      std::fprintf(stderr, "score: %lld/%lld trips (%lld failed), %.1f trips/min, ETA %.0f s\n",
                   static_cast<long long>(done), static_cast<long long>(total),
                   static_cast<long long>(failed), rate * 60.0, eta);
    };
  }
  Store store(o.db, Store::Mode::kMustExist);
  nlohmann::json inferred = nlohmann::json::array();
  if (o.infer_lines && !o.refresh_only) {
    // Before the batch: a new or re-inferred profile changes the parameter
    // hash, so the batch below analyses the route's trips on it.
    InferLinesOptions io;
    io.reinfer_min_new = o.reinfer_after;
    io.estimator.threads = std::max(o.jobs, 1);
    for (const InferLinesResult& r : infer_missing_lines(store.db(), io)) {
      if (!o.quiet)
        std::fprintf(stderr, "infer-lines: route %s: %s: %s\n", r.route.c_str(), r.action.c_str(),
                     r.message.c_str());
      inferred.push_back({{"route", r.route}, {"action", r.action}, {"message", r.message},
                          {"new_trips", r.new_trips}});
    }
  }
  const BatchSummary s = run_batch(store, b);
  if (o.json) {
    nlohmann::json j = summary_json(s);
    if (o.infer_lines) j["infer_lines"] = inferred;
    std::cout << j.dump() << "\n";
  } else {
    for (const auto& [id, err] : s.failures) std::cout << "failed\ttrip " << id << "\t" << err << "\n";
    for (const auto& [id, why] : s.quarantined)
      std::cout << "quarantined\ttrip " << id << "\t" << why << "\n";
    if (o.refresh_only) {
      std::cout << (s.refreshed ? "refreshed " + std::to_string(s.scores) + " scores"
                                : std::string("nothing to refresh (no complete run)"))
                << "\n";
    } else if (!s.run_id) {
      std::cout << "nothing to score: every trip has a current analysis"
                << (s.refreshed ? " (cohort scores refreshed)" : "") << "\n";
    } else {
      const std::string no_line =
          s.trips_without_line > 0
              ? ", " + std::to_string(s.trips_without_line) + " without a line profile (no forces)"
              : "";
      const std::string quarantined =
          s.trips_quarantined > 0
              ? ", " + std::to_string(s.trips_quarantined) + " quarantined (not scored)"
              : "";
      std::printf("run %lld%s: %lld trips scored (%lld ok%s, %lld failed%s) in %.1f s, %.1f trips/min"
                  "%s\n",
                  static_cast<long long>(*s.run_id), s.resumed ? " (resumed)" : "",
                  static_cast<long long>(s.trips_done), static_cast<long long>(s.trips_ok),
                  no_line.c_str(), static_cast<long long>(s.trips_failed), quarantined.c_str(),
                  s.timings.wall_s,
                  s.trips_per_min(),
                  s.refreshed ? (", " + std::to_string(s.scores) + " scores refreshed").c_str()
                              : "");
    }
  }
  if (s.run_id && !s.complete) return ltd::cli::kExitPartial;  // --stop-after
  return s.run_trips_failed > 0 ? ltd::cli::kExitPartial : ltd::cli::kExitOk;
}

ltd::cli::Command reg{
    "score", "Analyse and score every trip without a current analysis (nightly batch)",
    [](CLI::App& app) {
      auto o = std::make_shared<Opts>();
      app.add_option("--db", o->db, "Store file")->required();
      app.add_option("-j,--jobs", o->jobs, "Worker threads")
          ->check(CLI::Range(1, 256))
          ->capture_default_str();
      app.add_option("--since", o->since, "Only trips starting on or after YYYY-MM-DD (an existing date)");
      app.add_flag("--rebuild", o->rebuild,
                   "New run over every trip, replayed from its events, current or not");
      app.add_option("--shard", o->shard,
                     "I/N: only trips with id % N == I (N processes split the work)");
      app.add_option("--line", o->line, "Line profile name for every trip (default: by route)");
      app.add_option("--checks", o->checks,
                     "Checks config (JSON: threshold overrides, depot tables; docs/checks.md)");
      app.add_option("--formation", o->formation,
                     "Formation for every trip (default: the trip's, else the equivalent "
                     "consist of the header)");
      app.add_option("--profile", o->profiles,
                     "Custom score profile JSON {name, w_f, w_e, w_t, w_m} (repeatable)");
      app.add_flag("--refresh-only", o->refresh_only,
                   "Only recompute the cohort scores over the current results");
      app.add_option("--stop-after", o->stop_after,
                     "Stop after N trips, leaving the run to be continued (testing)")
          ->group("");
      app.add_option("--trip-delay-ms", o->trip_delay_ms,
                     "Sleep after each trip (testing kill and resume)")
          ->group("");
      app.add_flag("--infer-lines", o->infer_lines,
                   "First infer a line profile for every route without a surveyed one, and "
                   "infer again when enough new trips arrived (docs/line-infer.md)");
      app.add_option("--reinfer-after", o->reinfer_after,
                     "With --infer-lines: at least this many new trips (and half the trips "
                     "the profile rests on) before inferring again")
          ->check(CLI::Range(std::int64_t{1}, std::int64_t{1000000}))
          ->capture_default_str();
      app.add_flag("--json", o->json, "JSON summary on stdout");
      app.add_flag("-q,--quiet", o->quiet, "No progress on stderr");
      app.footer(
          "Each trip is committed in its own transaction: a killed batch keeps its finished "
          "trips and the next batch of the same shard continues the run. A trip that fails "
          "is recorded (status failed) and the batch goes on; a trip whose record is implausible "
          "is quarantined (listed with its reasons, not scored, in no cohort). Scores (safety_first, "
          "energy_first, custom profiles) are refreshed in one transaction at the end. "
          "Exit 0 all ok, 1 some trips failed, 2 usage, 3 store failure.");
      return [o]() { return run(*o); };
    }};

}  // namespace
