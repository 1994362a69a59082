#pragma once
// Read side of the event store: stored trips with their header facts.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "service/store/sqlite.h"

namespace ltd::store {

struct TripSummary {
  std::int64_t id = 0, file_id = 0;
  std::string file_name, file_sha256;
  std::optional<std::string> train_number, driver_id, driver_name, co_driver_id, loco_type,
      loco_number, route, service_kind, loco_role, start_date;
  std::optional<double> gross_t, length_units, payload_t, pipe_standard_kpa;
  std::optional<std::int64_t> cars;
  std::int64_t start_ms = 0, end_ms = 0, row_count = 0;
  std::string facts_json;  // [[key, value], ...] as stored
  // Other files of this trip (docs/store.md "Trip identity"): file_copies rows.
  struct Copy {
    std::int64_t file_id = 0;
    std::string file_name, file_sha256, rule;  // rule: content | same-trip
  };
  std::vector<Copy> copies;
  // Stored before schema 0010 as a trip of its own though its content repeats
  // this earlier trip's (view duplicate_trips): not analysed or scored.
  std::optional<std::int64_t> duplicate_of;
};

// All trips ordered by id.
std::vector<TripSummary> list_trips(Connection& db);

}  // namespace ltd::store
