#pragma once
// Trip identity by content (docs/store.md "Trip identity"): a trip is known by the
// SHA-256 of a canonical form of its header facts and records *as stored*, so two
// files that store the same content (another encoding, line endings, BOM, a
// trailing newline, .xls or text) are one trip, whatever their bytes.
//
// Canonical form, version 1 (each value: a tag byte, then its bytes):
//   "ltd-trip-content/1\n"
//   per record in seq order: 'R', then the kRecordFields values in that order;
//   then 'H', then the kHeaderFields values in that order.
//   NULL -> 0x00; integer -> 0x01 + 8 bytes big-endian two's complement;
//   real -> 0x02 + the 8 bytes big-endian of the IEEE-754 double (-0.0 as +0.0);
//   text -> 0x03 + 4 bytes big-endian length + the UTF-8 bytes (stored texts are
//   UTF-8 already; empty texts are stored as NULL except event_name).
// What is left out: ids, seq (it is the order), the source line (layouts differ in
// how many lines the header takes), files.* (encoding, separator, km unit, column
// names) and trips.facts (raw key names differ between layouts; the typed columns
// hold what they mean), start_ms / end_ms / row_count (they follow from the rows).
#include <cstdint>
#include <string>
#include <string_view>

#include "service/store/sqlite.h"

namespace ltd::store {

enum class FieldType { kInteger, kReal, kText };
struct CanonicalField {
  const char* column;
  FieldType type;
};

// records columns in canonical order.
inline constexpr CanonicalField kRecordFields[] = {
    {"source_seq", FieldType::kInteger}, {"time_ms", FieldType::kInteger},
    {"event_name", FieldType::kText},    {"event_code", FieldType::kInteger},
    {"route_id", FieldType::kText},      {"km_post_m", FieldType::kReal},
    {"distance_m", FieldType::kReal},    {"signal_id", FieldType::kText},
    {"signal_type", FieldType::kText},   {"cab_signal", FieldType::kText},
    {"speed_kmh", FieldType::kReal},     {"limit_kmh", FieldType::kReal},
    {"handle_state", FieldType::kText},  {"neutral", FieldType::kInteger},
    {"direction", FieldType::kInteger},  {"mode", FieldType::kText},
    {"handle_level", FieldType::kReal},  {"pipe_kpa", FieldType::kReal},
    {"cylinder_kpa", FieldType::kReal},  {"eq_res_kpa", FieldType::kReal},
    {"eq_res2_kpa", FieldType::kReal},   {"rpm_current", FieldType::kReal},
    {"other", FieldType::kText},         {"extra", FieldType::kText},
};
// trips columns in canonical order.
inline constexpr CanonicalField kHeaderFields[] = {
    {"train_number", FieldType::kText},   {"driver_id", FieldType::kText},
    {"driver_name", FieldType::kText},    {"co_driver_id", FieldType::kText},
    {"loco_type", FieldType::kText},      {"loco_number", FieldType::kText},
    {"route", FieldType::kText},          {"service_kind", FieldType::kText},
    {"loco_role", FieldType::kText},      {"device", FieldType::kText},
    {"depot", FieldType::kText},          {"start_station", FieldType::kText},
    {"end_station", FieldType::kText},    {"start_date", FieldType::kText},
    {"gross_t", FieldType::kReal},        {"cars", FieldType::kInteger},
    {"length_units", FieldType::kReal},   {"payload_t", FieldType::kReal},
    {"loaded_cars", FieldType::kInteger}, {"empty_cars", FieldType::kInteger},
    {"passenger_cars", FieldType::kInteger}, {"pipe_standard_kpa", FieldType::kReal},
    {"formation", FieldType::kText},
};

// TripContentHash (service/store/sha256.h) streams this form into SHA-256.

// The content hash of a stored trip, computed from its trips and records rows.
std::string stored_trip_content_sha256(sqlite3* db, std::int64_t trip_id);

// Registers the SQL function ltd_trip_content_sha256(trip_id) on `db` (used by
// migration 0010 to give every trip stored before it its hash). Store does it
// on every open.
void register_trip_identity_sql(Connection& db);

}  // namespace ltd::store
