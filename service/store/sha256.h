#pragma once
// SHA-256 (OpenSSL libcrypto) as lowercase hex: the content address of files,
// and of trips (TripContentHash: the canonical form of service/store/trip_identity.h).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace ltd::store {

// 64 lowercase hex digits. Throws std::runtime_error if libcrypto fails.
std::string sha256_hex(std::string_view bytes);
// Lowercase hex of raw bytes (a digest).
std::string hex_lower(const unsigned char* bytes, std::size_t n);

// A trip's content address: streams the canonical form of a trip (version 1,
// service/store/trip_identity.h and docs/store.md "Trip identity") into SHA-256
// (buffered: one digest update per 64 KiB). The ingest feeds it the values it
// binds; stored_trip_content_sha256 the values it reads back.
class TripContentHash {
 public:
  TripContentHash();
  ~TripContentHash();
  TripContentHash(const TripContentHash&) = delete;
  TripContentHash& operator=(const TripContentHash&) = delete;

  void record() { buf_.push_back('R'); }  // a record's values follow
  void header() { buf_.push_back('H'); }  // the header's values follow
  void null() { buf_.push_back('\0'); }
  void integer(std::int64_t v);
  void real(double v);
  void text(std::string_view v);
  void integer(const std::optional<std::int64_t>& v) { v ? integer(*v) : null(); }
  void real(const std::optional<double>& v) { v ? real(*v) : null(); }
  // 64 lowercase hex digits; the object is spent afterwards.
  std::string finish_hex();

 private:
  void flush();
  std::string buf_;
  void* ctx_ = nullptr;  // EVP_MD_CTX
};


}  // namespace ltd::store
