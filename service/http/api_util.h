#pragma once
// Shared helpers of the API handlers: column -> JSON, read snapshots, the
// profile parameter, a small cache of computed responses keyed by the store's
// projection generation.
#include <nlohmann/json.hpp>

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <functional>
#include <mutex>
#include <string>
#include <unordered_map>

#include "service/http/api.h"
#include "service/store/sqlite.h"

namespace ltd::http {

// SQLite column -> JSON (NULL -> null, integer, real, text).
nlohmann::json column_json(const store::Statement& st, int col);
// Every column of the current row as an object keyed by column name.
nlohmann::json row_object(const store::Statement& st);

// A read transaction on a reader connection: every query of one handler sees
// one snapshot, so a batch committing meanwhile is seen whole or not at all.
class ReadSnapshot {
 public:
  explicit ReadSnapshot(store::Connection& c);
  ~ReadSnapshot();
  ReadSnapshot(const ReadSnapshot&) = delete;
  ReadSnapshot& operator=(const ReadSnapshot&) = delete;

 private:
  store::Connection& c_;
};

// ?profile= (default safety_first); 400 when not a profile the store has scores for
// and not a built-in name.
std::string profile_param(const ApiRequest& r, store::Connection& db);

// Generation of the projections: changes whenever a run completes or a cohort
// refresh, an ingest or an optimiser recommendation commits. Cheap (four
// indexed MAX queries).
std::string projection_generation(store::Connection& db);

// Thread-safe memo of response bodies keyed by string, cleared whenever the
// generation changes. Bounded in entries. Concurrent requests for the same
// key and generation compute it once: the others wait for that answer.
class ResponseCache {
 public:
  explicit ResponseCache(std::size_t max_entries = 4096) : max_(max_entries) {}
  ApiResponse get_or_compute(const std::string& generation, const std::string& key,
                             const std::function<ApiResponse()>& compute);

 private:
  struct InFlight {
    bool done = false;
    ApiResponse response;
    std::exception_ptr error;
  };
  std::mutex mu_;
  std::condition_variable cv_;
  std::string generation_;
  std::unordered_map<std::string, ApiResponse> entries_;
  std::unordered_map<std::string, std::shared_ptr<InFlight>> in_flight_;  // generation \x1f key
  std::size_t max_;
};

std::int64_t path_id(const ApiRequest& r, const std::string& name);  // 400 unless integer

}  // namespace ltd::http
