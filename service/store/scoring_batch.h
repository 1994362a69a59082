#pragma once
// The nightly batch behind `ltdscore score` (docs/store.md "Projections"):
// analyse every trip that has no current analysis, in parallel, one short
// transaction per trip, then refresh the cohort scores.
//
// Workers (one read connection each) load a trip from its events and run the
// pure analysis; one writer (the calling thread, the Store's connection)
// commits each trip's rows in its own transaction. A killed batch keeps the
// finished trips; the next batch of the same shard continues the same run.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/analysis/scoring.h"
#include "engine/analysis/trip_analysis.h"
#include "service/store/store.h"
#include "service/store/trip_loader.h"

namespace ltd::store {

struct BatchOptions {
  int jobs = 1;                   // worker threads (>= 1)
  std::string since;              // "YYYY-MM-DD": only trips starting on or after
  bool rebuild = false;           // a new run over every trip, current or not
  int shard_index = 0, shard_count = 1;  // trips with id % count == index
  TripContextOptions context;     // --line / --formation
  std::vector<analysis::ScoreProfile> custom_profiles;  // --profile
  bool refresh_only = false;      // no analysis, only the cohort refresh
  bool refresh = true;            // refresh the cohort at the end when stale
  std::string engine_version = "dev";
  analysis::AnalysisOptions analysis;
  // Stop after this many trips were written (tests of resumption); 0 = no limit.
  std::int64_t stop_after = 0;
  // Sleep this long after each trip's analysis (kill tests need a slow batch); 0 = none.
  int trip_delay_ms = 0;
  // Called by the writer after each trip (done, total, failed so far, seconds).
  std::function<void(std::int64_t done, std::int64_t total, std::int64_t failed, double wall_s)>
      progress;
};

struct BatchTimings {  // seconds summed over all trips (CPU time of the workers)
  double load_s = 0, context_s = 0, analysis_s = 0, reconstruction_s = 0, serialize_s = 0;
  double write_s = 0;   // writer thread
  double refresh_s = 0;
  double wall_s = 0;    // whole batch
};

struct BatchSummary {
  std::optional<std::int64_t> run_id;  // none when there was nothing to do
  bool resumed = false;                // continued a run a killed batch left running
  std::string parameter_hash;
  std::string shard;                   // "I/N" or ""
  std::int64_t trips_total = 0;        // trips of the run (including resumed ones)
  std::int64_t trips_done = 0;         // written by this batch
  std::int64_t trips_ok = 0, trips_failed = 0;  // of this batch
  std::int64_t trips_quarantined = 0;  // of this batch: failed the data-quality gate
  std::int64_t trips_without_line = 0;  // ok trips of this batch analysed without a line profile
  std::int64_t run_trips_failed = 0;   // failed trips of the whole run (resumed part too)
  std::int64_t abandoned_runs = 0;     // dead runs of other kinds marked failed
  bool complete = false;               // the run reached status complete
  bool refreshed = false;
  std::int64_t refresh_id = 0, scores = 0;
  std::vector<std::string> profiles;
  std::vector<std::pair<std::int64_t, std::string>> failures;  // trip id, error
  std::vector<std::pair<std::int64_t, std::string>> quarantined;  // trip id, reasons
  BatchTimings timings;
  double trips_per_min() const {
    return timings.wall_s > 0 ? trips_done * 60.0 / timings.wall_s : 0.0;
  }
};

// Runs the batch on `store` (a file store: workers open their own
// connections to store.path()). Takes an exclusive lock file
// "<db>.score[-I-N].lock" for the shard; throws StoreError when another batch
// of the same shard holds it. Store failures throw (the run stays running and
// is continued by the next batch).
BatchSummary run_batch(Store& store, const BatchOptions& options);

// Parses "I/N" (0 <= I < N); throws std::invalid_argument.
std::pair<int, int> parse_shard(const std::string& text);

}  // namespace ltd::store
