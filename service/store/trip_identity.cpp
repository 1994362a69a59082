#include "service/store/trip_identity.h"

#include <openssl/evp.h>

#include <bit>
#include <cstring>
#include <span>
#include <stdexcept>

#include "service/store/sha256.h"

namespace ltd::store {
namespace {

constexpr std::string_view kPrefix = "ltd-trip-content/1\n";
constexpr std::size_t kFlushAt = 64 * 1024;

void put_be64(std::string& out, std::uint64_t u) {
  char b[8];
  for (int i = 7; i >= 0; --i) {
    b[i] = static_cast<char>(u & 0xff);
    u >>= 8;
  }
  out.append(b, 8);
}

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

TripContentHash::TripContentHash() {
  auto* c = EVP_MD_CTX_new();
  if (!c || EVP_DigestInit_ex(c, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(c);
    throw std::runtime_error("sha256: EVP_DigestInit failed");
  }
  ctx_ = c;
  buf_.reserve(kFlushAt + 4096);
  buf_.append(kPrefix);
}

TripContentHash::~TripContentHash() { EVP_MD_CTX_free(static_cast<EVP_MD_CTX*>(ctx_)); }

void TripContentHash::flush() {
  if (!buf_.empty() &&
      EVP_DigestUpdate(static_cast<EVP_MD_CTX*>(ctx_), buf_.data(), buf_.size()) != 1)
    throw std::runtime_error("sha256: EVP_DigestUpdate failed");
  buf_.clear();
}

void TripContentHash::integer(std::int64_t v) {
  buf_.push_back('\1');
  put_be64(buf_, static_cast<std::uint64_t>(v));
}

void TripContentHash::real(double v) {
  if (v == 0.0) v = 0.0;  // -0.0 and +0.0 are one value
  buf_.push_back('\2');
  put_be64(buf_, std::bit_cast<std::uint64_t>(v));
}

void TripContentHash::text(std::string_view v) {
  buf_.push_back('\3');
  const auto n = static_cast<std::uint32_t>(v.size());
  const char len[4] = {static_cast<char>(n >> 24), static_cast<char>(n >> 16),
                       static_cast<char>(n >> 8), static_cast<char>(n)};
  buf_.append(len, 4);
  if (buf_.size() + v.size() > kFlushAt) {
    flush();
    if (EVP_DigestUpdate(static_cast<EVP_MD_CTX*>(ctx_), v.data(), v.size()) != 1)
      throw std::runtime_error("sha256: EVP_DigestUpdate failed");
    return;
  }
  buf_.append(v);
  if (buf_.size() >= kFlushAt) flush();
}

std::string TripContentHash::finish_hex() {
  flush();
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_DigestFinal_ex(static_cast<EVP_MD_CTX*>(ctx_), md, &len) != 1 || len != 32)
    throw std::runtime_error("sha256: EVP_DigestFinal failed");
  return hex_lower(md, len);
}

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
