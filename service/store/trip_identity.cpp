#include "service/store/trip_identity.h"

#include <cstring>
#include <span>
#include <stdexcept>

#include "service/store/sha256.h"

namespace ltd::store {
namespace {

std::string column_list(std::span<const CanonicalField> fields) {
  std::string s;
  for (const CanonicalField& f : fields) {
    if (!s.empty()) s += ", ";
    s += f.column;
  }
  return s;
}

void hash_columns(TripContentHash& h, sqlite3_stmt* st, std::span<const CanonicalField> fields) {
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const int c = static_cast<int>(i);
    if (sqlite3_column_type(st, c) == SQLITE_NULL) {
      h.null();
      continue;
    }
    switch (fields[i].type) {  // by the declared type, not the storage class
      case FieldType::kInteger:
        h.integer(static_cast<std::int64_t>(sqlite3_column_int64(st, c)));
        break;
      case FieldType::kReal:
        h.real(sqlite3_column_double(st, c));
        break;
      case FieldType::kText: {
        const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(st, c));
        h.text(std::string_view(p ? p : "", static_cast<std::size_t>(sqlite3_column_bytes(st, c))));
        break;
      }
    }
  }
}

void sql_trip_content_sha256(sqlite3_context* ctx, int, sqlite3_value** argv) {
  try {
    const std::string hex =
        stored_trip_content_sha256(sqlite3_context_db_handle(ctx), sqlite3_value_int64(argv[0]));
    sqlite3_result_text(ctx, hex.data(), static_cast<int>(hex.size()), SQLITE_TRANSIENT);
  } catch (const std::exception& e) {
    sqlite3_result_error(ctx, e.what(), -1);
  }
}

}  // namespace

std::string stored_trip_content_sha256(sqlite3* db, std::int64_t trip_id) {
  TripContentHash h;
  {
    Statement st(db, "SELECT " + column_list(kRecordFields) +
                         " FROM records WHERE trip_id = ?1 ORDER BY seq");
    st.bind(1, trip_id);
    while (st.step()) {
      h.record();
      hash_columns(h, st.handle(), kRecordFields);
    }
  }
  Statement st(db, "SELECT " + column_list(kHeaderFields) + " FROM trips WHERE id = ?1");
  st.bind(1, trip_id);
  if (!st.step()) throw std::runtime_error("no trip " + std::to_string(trip_id));
  h.header();
  hash_columns(h, st.handle(), kHeaderFields);
  return h.finish_hex();
}

void register_trip_identity_sql(Connection& db) {
  const int rc = sqlite3_create_function(db.handle(), "ltd_trip_content_sha256", 1, SQLITE_UTF8,
                                         nullptr, sql_trip_content_sha256, nullptr, nullptr);
  if (rc != SQLITE_OK) throw SqliteError("register ltd_trip_content_sha256", rc);
}

}  // namespace ltd::store
