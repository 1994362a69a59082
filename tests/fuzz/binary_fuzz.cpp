// libFuzzer target for decode_lkj_binary: any input must either decode or throw
// ParseError naming a byte offset inside the input. Any other exception, crash,
// leak, hang or sanitizer report is a bug.
// Seed corpus: tests/fuzz/corpus/binary/ (synthetic records, make_binary_seeds.py).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ingest/lkj_binary.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  ltd::ingest::BinaryStats stats;
  try {
    const ltd::ingest::ParsedFile f = ltd::ingest::decode_lkj_binary(bytes, {}, &stats);
    // Invariants of an accepted record.
    if (stats.rows != static_cast<std::int64_t>(f.rows.size())) __builtin_trap();
    if (stats.records < stats.rows) __builtin_trap();
    for (const auto& r : f.rows) {
      if (r.line < 1 || r.line > stats.records) __builtin_trap();
      if (r.event_name.empty()) __builtin_trap();
      if (r.speed_kmh && (*r.speed_kmh < 0 || *r.speed_kmh > 9999)) __builtin_trap();
      if (r.km_post_m && *r.km_post_m < 0) __builtin_trap();
    }
  } catch (const ltd::ingest::ParseError& e) {
    if (!e.byte_offset || *e.byte_offset < 0 || *e.byte_offset > static_cast<std::int64_t>(size))
      __builtin_trap();
  }
  return 0;
}
