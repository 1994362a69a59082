#pragma once
// Decoder of the on-board LKJ binary record (<train>_<...>_<driver>_<n>.MMDD,
// magic B0 F0, packed BCD) into the same typed model as the text exports
// (engine/analysis/trip_record.h), so the store and the analysis take either unchanged.
// The format, what is known, inferred and unknown: docs/lkj-binary.md; the
// code follows its sections (§ numbers below).
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ingest/lkj_parser.h"

namespace ltd::ingest {

// §5.2: every record type the decoder knows, (code, length without the trailer).
std::vector<std::pair<std::uint16_t, int>> lkj_binary_record_types();

// §1: true when `bytes` starts with the magic B0 F0 (whatever the file is called).
bool is_lkj_binary(std::string_view bytes);

// What a decode met, for the ingest report (§6).
struct BinaryStats {
  std::int64_t records = 0;  // frames read after the header
  std::int64_t rows = 0;     // record rows handed to the sink
  std::int64_t silent = 0;   // records the exports show no row for, kept in a row's `extra`
  std::int64_t unknown = 0;  // records of a type not in the table, kept as rows "0x...."
  // Unknown types met, "0xB2A1" -> count, in order of first appearance.
  std::vector<std::pair<std::string, std::int64_t>> unknown_types;
};

// Decodes a whole binary record, handing rows to `sink` (RowSink contract of
// parse_lkj_stream; km posts are metres, meta.km_unit is "m", meta.encoding
// "lkj-binary"). Throws ParseError naming the byte offset (ParseError::byte_offset)
// of what it refuses; `stats` (optional) is filled as far as the decode got.
ParsedFile decode_lkj_binary_stream(std::string_view bytes, const ParseOptions& options,
                                    RowSink& sink, BinaryStats* stats = nullptr);

// The same into a ParsedFile with its rows (tests, tools).
ParsedFile decode_lkj_binary(std::string_view bytes, const ParseOptions& options = {},
                             BinaryStats* stats = nullptr);

}  // namespace ltd::ingest
