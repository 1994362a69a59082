#pragma once
// What every API handler may use: the store path, the config, and a read-only
// SQLite connection of its own thread (WAL: readers never block or get blocked
// by an ingest or a nightly batch).
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "service/http/api.h"
#include "service/http/config.h"
#include "service/store/sqlite.h"

namespace ltd::http {

struct ApiContext {
  std::string db_path;
  ServerConfig config;
  std::string version;

  // Read-only connection owned by the calling thread (opened on first use).
  store::Connection& reader() const;
};

// Every route of /api/v1 (routes.cpp lists the registrations).
Router build_router(const ApiContext& ctx);

// Registration functions, one per API file. `ctx` must outlive the router.
void register_meta_routes(Router& r, const ApiContext& ctx);
void register_driver_routes(Router& r, const ApiContext& ctx);
void register_trip_routes(Router& r, const ApiContext& ctx);
void register_scene_routes(Router& r, const ApiContext& ctx);
void register_write_routes(Router& r, const ApiContext& ctx);

// Reconstructed series of a trip's scenes (current projection) at the given
// record times (nearest sample within 1 s, NaN outside every reconstructed
// scene), for a /series response; and the force along the train at the worst
// moment of each scene (api_series.cpp).
void reconstructed_at(store::Connection& db, std::int64_t trip_id, const std::vector<double>& t_s,
                      std::vector<double>& speed, std::vector<double>& max_tensile,
                      std::vector<double>& max_compressive);
nlohmann::json trip_force_profiles(store::Connection& db, std::int64_t trip_id);

}  // namespace ltd::http
