#include "service/store/sha256.h"

#include <openssl/evp.h>

#include <bit>
#include <memory>
#include <stdexcept>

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

}  // namespace

std::string sha256_hex(std::string_view bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &len, EVP_sha256(), nullptr) != 1 || len != 32)
    throw std::runtime_error("sha256: EVP_Digest failed");
  return hex_lower(md, len);
}

std::string hex_lower(const unsigned char* bytes, std::size_t n) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(2 * n, '0');
  for (std::size_t i = 0; i < n; ++i) {
    out[2 * i] = kHex[bytes[i] >> 4];
    out[2 * i + 1] = kHex[bytes[i] & 15];
  }
  return out;
}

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

}  // namespace ltd::store
