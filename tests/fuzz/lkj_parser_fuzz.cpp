// libFuzzer target for parse_lkj: any input must either parse or throw ParseError.
// Any other exception, crash, leak or sanitizer report is a bug.
// Seed corpus: tests/fuzz/corpus/lkj_parser/ (copies of tests/fixtures/lkj/, the .xls
// layouts included: an .xls goes through libfreexl first).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ingest/lkj_parser.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The last byte, when present, picks the options so they are fuzzed too.
  static const char* kEncodings[] = {"auto", "utf-8", "gbk", "auto"};
  static const char* kKmUnits[] = {"auto", "m", "km", "auto"};
  ltd::ingest::ParseOptions options;
  if (size > 0) {
    const std::uint8_t o = data[size - 1];
    options.encoding = kEncodings[o & 3];
    options.km_unit = kKmUnits[(o >> 2) & 3];
    if (o & 16) options.file_name = "3501_12_2034_1.1214";
  }
  try {
    const ltd::ingest::ParsedFile f = ltd::ingest::parse_lkj(
        std::string_view(reinterpret_cast<const char*>(data), size), options);
    // Invariants of an accepted file.
    if (f.separator != ',' && f.separator != '\t') __builtin_trap();
    if (f.warnings.size() > ltd::ingest::kMaxWarnings) __builtin_trap();
    if (f.warning_count < static_cast<std::int64_t>(f.warnings.size())) __builtin_trap();
    for (const auto& r : f.rows) {
      if (r.line < 1) __builtin_trap();
      if (r.speed_kmh && (*r.speed_kmh < 0 || *r.speed_kmh > 400)) __builtin_trap();
      if (r.pipe_kpa && (*r.pipe_kpa < -50 || *r.pipe_kpa > 1200)) __builtin_trap();
    }
  } catch (const ltd::ingest::ParseError&) {
  }
  return 0;
}
