#pragma once
// The SQL of the ingest pipeline (docs/store.md): the statements that insert a
// file's files, trips and records rows, the look-ups of what is already stored
// (the same bytes, the same trip), and how a store refusal (a CHECK constraint)
// is traced back to the file column it is about. Internal to service/ingest/:
// callers use ingest_files.h.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/analysis/trip_record.h"
#include "ingest/columns.h"
#include "service/store/sqlite.h"

namespace ltd::ingest {

// --- inserts -----------------------------------------------------------------

// The trips row of a file: 29 parameters in kHeaderFields order
// (service/store/trip_identity.h), then start_ms, end_ms, row_count, facts.
inline constexpr std::string_view kInsertTrip =
    "INSERT INTO trips (id, file_id, train_number, driver_id, driver_name, co_driver_id, loco_type, "
    "loco_number, route, service_kind, loco_role, device, depot, start_station, end_station, "
    "start_date, gross_t, cars, length_units, payload_t, loaded_cars, empty_cars, "
    "passenger_cars, pipe_standard_kpa, formation, start_ms, end_ms, row_count, facts) VALUES "
    "(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, "
    "?20, ?21, ?22, ?23, ?24, ?25, ?26, ?27, ?28, ?29)";

// Parameters of one records row in the multi-row INSERT.
inline constexpr int kRecordParams = 27;

// Rows per multi-row records INSERT on this connection (at most 1024, fewer when
// the SQLite build allows fewer parameters).
std::size_t chunk_rows(store::Connection& db);
// "INSERT INTO records (...) VALUES (?,...),(?,...)" for `rows` rows.
std::string records_insert_sql(std::size_t rows);

// records.mode of a handle mode: "idle" | "traction" | "brake".
const char* mode_text(analysis::HandleMode m);

// True for SQLITE_CONSTRAINT and its extended codes: the row's fault, not the store's.
bool is_constraint(const store::SqliteError& e);

// The facts of a files row (the parsed file's, or a copy's).
struct FileFacts {
  std::string encoding;
  char separator = ',';
  std::string km_unit;
  std::vector<std::string> columns;
};

// Inserts the files row; returns its id. A CHECK refusal is the file's fault
// (ParseError at line 1 of `name`); other store failures throw SqliteError.
std::int64_t insert_file_row(store::Connection& db, const std::string& sha,
                             const std::string& name, std::int64_t size, const FileFacts& f);

// Foreign keys off for one ingest transaction (set before BEGIN, restored after
// COMMIT / ROLLBACK: the pragma is a no-op inside a transaction). The ingest
// writes records of one new trip id, then that trips row, then checks it
// (StoreSink::end): the references are verified once per file instead of one
// parent lookup per row (and, deferred, a scan of the file's records at the
// trips insert): about 0.25 s per million rows.
class ForeignKeysOff {
 public:
  explicit ForeignKeysOff(store::Connection& db) : db_(db) { db_.exec("PRAGMA foreign_keys=OFF"); }
  ~ForeignKeysOff() {
    try {
      db_.exec("PRAGMA foreign_keys=ON");
    } catch (...) {
    }
  }
  ForeignKeysOff(const ForeignKeysOff&) = delete;
  ForeignKeysOff& operator=(const ForeignKeysOff&) = delete;

 private:
  store::Connection& db_;
};

// --- what is stored already ----------------------------------------------------

// A stored file with the same bytes: its id, its trip (its own or the one it is
// a copy of) and that trip's row count.
struct Existing {
  std::int64_t file_id;
  std::optional<std::int64_t> trip_id;
  std::int64_t rows;
};
std::optional<Existing> find_file(store::Connection& db, const std::string& sha);

// The file is another copy of a stored trip (docs/store.md "Trip identity"): the
// caller rolls back and reports it as a duplicate of that trip.
struct SameTrip {
  std::int64_t trip_id = 0, file_id = 0, rows = 0;
  std::string rule;  // "content" | "same-trip" (file_copies.rule)
};

// The stored trip whose canonical content hash is `content_sha256`, if any.
std::optional<SameTrip> stored_same_content(store::Connection& db,
                                            const std::string& content_sha256);

// The stored trip of the other format (a binary record against a text export,
// either way round) starting at `start_ms` and ending within
// kSameTripEndToleranceMs of `end_ms`, whose train number, driver id and
// locomotive number agree wherever both give them. Two text exports of one record
// stay two trips (docs/store.md).
std::optional<SameTrip> stored_same_trip(store::Connection& db, std::int64_t start_ms,
                                         std::int64_t end_ms, const analysis::TripHeader& h, bool binary);

// --- file names and refused columns -------------------------------------------------

// The last path component of `name` (`name` itself when it has none).
std::string base_name(const std::string& name);
// Every stored text is valid UTF-8 (docs/store.md "File names"): each byte that
// does not belong to well-formed UTF-8 becomes U+FFFD.
std::string replace_invalid_utf8(std::string_view s);
// The file name as stored: base name, valid UTF-8.
std::string stored_file_name(const std::string& name);
// Lower-case hex of the bytes of `s` (a non-UTF-8 file name's bytes).
std::string hex_of(std::string_view s);

// 0-based file column holding `kind`, npos when the file has none.
std::size_t column_index(const std::vector<std::string>& cols, Column kind);

// The 0-based file column a store CHECK failure is about: "CHECK constraint
// failed: speed_kmh BETWEEN 0 AND 400" -> the column read into speed_kmh (the
// store's column names are the English aliases). npos when it cannot tell.
std::size_t refused_column(const std::vector<std::string>& cols, std::string_view msg);

}  // namespace ltd::ingest
