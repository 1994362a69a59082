#pragma once
// Reading the check-list projections (schema/0008_checks.sql, docs/checks.md):
// one trip's items, a driver's counts per item over a period, the fleet's
// counts per item and driver, and the queries of the period export
// (service/http/checks_export.h). Only the current analysis of each trip is read.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>

#include "service/store/sqlite.h"

namespace ltd::store {

// A period of trip start times: [from_ms, to_ms), either end open.
struct Period {
  std::optional<std::int64_t> from_ms, to_ms;
};

// {trip_id, analysed, checks: [{id, item, name_en, group, judged, status,
// reason, hits: [...]}]}; analysed = false (checks empty) without a current
// ok analysis.
nlohmann::json trip_checks(Connection& db, std::int64_t trip_id);

// {driver_id, trips (analysed in the period), items: [{id, item, name_en,
// group, judged, rule_zh, rule_en, fired_trips, hits, evaluated_trips,
// trips: [{trip_id, start_ms, hits, t_s, km_post_m, message_zh,
// message_en}]}]}: every item fired at least once, most hits first.
nlohmann::json driver_check_counts(Connection& db, const std::string& driver_id,
                                   const Period& period);

// {trips, drivers: [ids], items: [{id, item, name_en, group, judged,
// fired_trips, hits, evaluated_trips, by_driver: {driver: {hits, trips}}}]}:
// every item of the catalogue (catalogue order), with its counts.
nlohmann::json fleet_check_counts(Connection& db, const Period& period);

// The SQL of every hit of the period with its trip, time order: columns
// trip_id, driver_id, driver_name, start_ms, train_number, check_id, seq,
// t_s, km_post_m, value, limit, unit, message_zh, message_en; parameters ?1
// from_ms (or NULL), ?2 to_ms (or NULL). And the counts per driver and item:
// driver_id, driver_name, check_id, fired_trips, hits.
extern const char* const kPeriodHitsSql;
extern const char* const kPeriodCountsSql;
void bind_period(Statement& st, const Period& period);

}  // namespace ltd::store
