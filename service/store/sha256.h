#pragma once
// SHA-256 (OpenSSL libcrypto) as lowercase hex: the content address of files.
#include <cstddef>
#include <string>
#include <string_view>

namespace ltd::store {

// 64 lowercase hex digits. Throws std::runtime_error if libcrypto fails.
std::string sha256_hex(std::string_view bytes);
// Lowercase hex of raw bytes (a digest).
std::string hex_lower(const unsigned char* bytes, std::size_t n);

}  // namespace ltd::store
