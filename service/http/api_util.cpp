#include "service/http/api_util.h"

#include <charconv>

namespace ltd::http {

nlohmann::json column_json(const store::Statement& st, int col) {
  switch (sqlite3_column_type(st.handle(), col)) {
    case SQLITE_NULL:
      return nullptr;
    case SQLITE_INTEGER:
      return st.int64(col);
    case SQLITE_FLOAT:
      return st.real(col);
    default:
      return st.text(col);
  }
}

nlohmann::json row_object(const store::Statement& st) {
  nlohmann::json o = nlohmann::json::object();
  for (int i = 0; i < st.columns(); ++i) o[st.column_name(i)] = column_json(st, i);
  return o;
}

ReadSnapshot::ReadSnapshot(store::Connection& c) : c_(c) { c_.exec("BEGIN"); }
ReadSnapshot::~ReadSnapshot() {
  try {
    c_.exec("COMMIT");
  } catch (...) {
  }
}

std::string profile_param(const ApiRequest& r, store::Connection& db) {
  auto p = query_string(r, "profile");
  if (!p) return "safety_first";
  if (*p == "safety_first" || *p == "energy_first") return *p;
  auto st = db.prepare("SELECT 1 FROM current_scores WHERE profile = ? LIMIT 1");
  st.bind(1, *p);
  if (!st.step()) throw ApiError(400, "InvalidParameter", "profile: unknown profile '" + *p + "'");
  return *p;
}

std::string projection_generation(store::Connection& db) {
  auto st = db.prepare(
      "SELECT (SELECT IFNULL(MAX(id), 0) FROM analysis_runs WHERE status = 'complete'), "
      "(SELECT IFNULL(MAX(id), 0) FROM score_refreshes), (SELECT IFNULL(MAX(id), 0) FROM trips), "
      "(SELECT IFNULL(MAX(id), 0) FROM recommendation_runs)");
  st.step();
  return std::to_string(st.int64(0)) + "/" + std::to_string(st.int64(1)) + "/" +
         std::to_string(st.int64(2)) + "/" + std::to_string(st.int64(3));
}

ApiResponse ResponseCache::get_or_compute(const std::string& generation, const std::string& key,
                                          const std::function<ApiResponse()>& compute) {
  const std::string flight_key = generation + '\x1f' + key;
  std::shared_ptr<InFlight> flight;
  {
    std::unique_lock<std::mutex> lock(mu_);
    if (generation != generation_) {
      entries_.clear();
      generation_ = generation;
    }
    auto it = entries_.find(key);
    if (it != entries_.end()) return it->second;
    auto f = in_flight_.find(flight_key);
    if (f != in_flight_.end()) {
      // Somebody computes this answer right now: wait for it.
      std::shared_ptr<InFlight> other = f->second;
      cv_.wait(lock, [&] { return other->done; });
      if (other->error) std::rethrow_exception(other->error);
      return other->response;
    }
    flight = std::make_shared<InFlight>();
    in_flight_.emplace(flight_key, flight);
  }
  ApiResponse r;
  std::exception_ptr error;
  try {
    r = compute();
  } catch (...) {
    error = std::current_exception();
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!error && r.status == 200 && generation == generation_) {
      if (entries_.size() >= max_) entries_.clear();
      entries_.emplace(key, r);
    }
    flight->done = true;
    flight->response = r;
    flight->error = error;
    in_flight_.erase(flight_key);
  }
  cv_.notify_all();
  if (error) std::rethrow_exception(error);
  return r;
}

std::int64_t path_id(const ApiRequest& r, const std::string& name) {
  const std::string& s = r.params.at(name);
  std::int64_t v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || v <= 0)
    throw ApiError(400, "InvalidParameter", name + ": not a valid id");
  return v;
}

}  // namespace ltd::http
