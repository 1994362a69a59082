#pragma once
// What every API handler may use: the store path, the config, and a read-only
// SQLite connection of its own thread (WAL: readers never block or get blocked
// by an ingest or a nightly batch).
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/analysis/checks.h"
#include "service/http/api.h"
#include "service/http/config.h"
#include "service/store/sqlite.h"

namespace ltd::http {

// A freshness barrier for the projection generation: fresh(read) returns the
// value of a read that began after fresh() was called, so it reflects every
// commit completed before the call, and one read serves every caller that
// arrived before it began. Reads run one at a time, each on the thread of one
// of the callers; the others sleep on a futex (no mutex to queue on) and
// take the published value from a seqlock.
//
// Why: with 64 server threads on 2 cores, one SQLite read transaction per
// request (BEGIN, PRAGMA data_version, COMMIT) made the threads queue on
// SQLite's shared-memory lock mutex of the WAL (held across a walk of every
// connection and an fcntl) whenever its holder was preempted: p99 of a cached
// feedback 28-71 ms against 15 ms with this barrier (docs/benchmarks.md).
class StatementCache;

class GenerationWatch {
 public:
  GenerationWatch();
  ~GenerationWatch();
  std::string fresh(const std::function<std::string()>& read);
  std::uint32_t reads() const { return finished_.load(); }  // reads published (tests)

  // For the read in progress only (one at a time, whichever thread runs it):
  // a connection of its own, so no thread pays a cold connection (schema,
  // page cache) while the others wait, and SQLite sees one reader here.
  std::unique_ptr<store::Connection> connection;
  std::unique_ptr<StatementCache> statements;
  std::string path;  // the store it watches (the first caller's)
  std::once_flag path_once;

 private:
  // 32-bit counters: std::atomic<uint32_t>::wait is a plain futex wait. They
  // wrap after 2^32 reads; comparisons are modulo 2^32.
  std::atomic<std::uint32_t> started_{0};   // reads begun
  std::atomic<std::uint32_t> finished_{0};  // number of the latest read published
  std::atomic<std::uint32_t> ended_{0};     // reads ended, published or not (waited on)
  std::atomic<bool> running_{false};        // a read is in progress
  // The latest value, NUL-padded, under a sequence lock (odd while written).
  static constexpr std::size_t kWords = 8;
  std::atomic<std::uint32_t> seq_{0};
  std::atomic<std::uint64_t> words_[kWords] = {};
};

struct ApiContext {
  std::string db_path;
  ServerConfig config;
  std::string version;
  // The checks config the API's rescore analyses with (serve --checks or the
  // config's "checks"; defaults without one), as `score --checks` does.
  analysis::RuleOptions check_rules;
  analysis::CheckOptions check_options;
  std::shared_ptr<GenerationWatch> generations = std::make_shared<GenerationWatch>();

  // Read-only connection owned by the calling thread (opened on first use).
  store::Connection& reader() const;
  // projection_generation() of the store as seen by a read transaction begun
  // after this call began (through `generations`). An answer computed in a
  // snapshot begun after this returns is never older than the value, so it
  // may be cached under it.
  std::string fresh_generation() const;
};

// Every route of /api/v1 (routes.cpp lists the registrations).
Router build_router(const ApiContext& ctx);

// Registration functions, one per API file. `ctx` must outlive the router.
void register_meta_routes(Router& r, const ApiContext& ctx);
void register_driver_routes(Router& r, const ApiContext& ctx);
void register_trip_routes(Router& r, const ApiContext& ctx);
void register_scene_routes(Router& r, const ApiContext& ctx);
void register_write_routes(Router& r, const ApiContext& ctx);
void register_quality_routes(Router& r, const ApiContext& ctx);  // quarantine
void register_line_routes(Router& r, const ApiContext& ctx);  // api_lines.cpp
void register_check_routes(Router& r, const ApiContext& ctx);  // api_checks.cpp

// Reconstructed series of a trip's scenes (current projection) at the given
// record times (nearest sample within 1 s, NaN outside every reconstructed
// scene), for a /series response; and the force along the train at the worst
// moment of each scene (api_series.cpp).
void reconstructed_at(store::Connection& db, std::int64_t trip_id, const std::vector<double>& t_s,
                      std::vector<double>& speed, std::vector<double>& max_tensile,
                      std::vector<double>& max_compressive);
nlohmann::json trip_force_profiles(store::Connection& db, std::int64_t trip_id);

}  // namespace ltd::http
