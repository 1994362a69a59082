#pragma once
// The LKJ export parser's API: what a parse gives (ParsedFile: the trip's
// header and rows, engine/analysis/trip_record.h, and the parser's warnings),
// its options and its error. km posts are converted to metres at parse time.
// See docs/lkj-format.md.
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "engine/analysis/trip_record.h"

namespace ltd::ingest {

// The record types (analysis::TripHeader, analysis::RecordRow, analysis::HandleMode)
// live in the engine's leaf header engine/analysis/trip_record.h, named there.

// Something the parser accepted but could not interpret: an unknown word in a text
// column (handle, event, signal), a header value that is not what its key expects, a
// locomotive type not in the alias table. The file is stored; the ingest report shows
// these. `column` is 1-based (0 = not a table cell), `field` the column or key name.
struct ParseWarning {
  std::int64_t line = 0, column = 0;
  std::string field, message;
};

// Detailed warnings kept per file (ParsedFile::warning_count counts them all).
inline constexpr std::size_t kMaxWarnings = 100;

struct ParsedFile {
  std::string encoding;      // "utf-8" | "utf-8-bom" | "gb18030"
  char separator = ',';      // ',' or '\t'
  std::string km_unit;       // "m" | "km" as decided for this file
  std::vector<std::string> columns;  // header names as found (UTF-8)
  analysis::TripHeader header;
  std::vector<analysis::RecordRow> rows;
  std::vector<ParseWarning> warnings;  // the first kMaxWarnings, in line order
  std::int64_t warning_count = 0;      // all of them
};

struct ParseOptions {
  std::string encoding = "auto";  // auto | utf-8 | gbk | gb18030
  std::string file_name;          // for the driver/train file-name pattern and messages
  std::string km_unit = "auto";   // auto | m | km
};

// A rejected file: where and why. what() is "file:line:column: reason".
class ParseError : public std::runtime_error {
 public:
  ParseError(std::string file, std::int64_t line, std::int64_t column, std::string field,
             std::string reason);
  // A refusal in a binary record (lkj_binary.h): what() is
  // "file: byte N (0xN): field: reason"; line and column stay 0.
  struct AtByte {
    std::int64_t offset;
  };
  ParseError(std::string file, AtByte at, std::string field, std::string reason);
  std::string file, field, reason;
  std::int64_t line = 0, column = 0;
  std::optional<std::int64_t> byte_offset;  // set by the AtByte form
};

// Parse a whole export held in memory. Pure; throws ParseError.
ParsedFile parse_lkj(std::string_view bytes, const ParseOptions& options = {});

// ---- Streaming form (the ingest path): no row vector is materialised.

// One record row as the streaming parser hands it over. Same fields and meaning as
// analysis::RecordRow except: text fields are views (empty = absent), `km_post` is the value as
// written (the file's unit is decided at the end, see RowSink), and `extra` pairs the
// header name with the raw text.
struct RowView {
  std::int64_t line = 0;
  std::optional<std::int64_t> seq;
  std::int64_t time_ms = 0;
  std::string_view event_name;
  std::optional<int> event_code;
  std::string_view route_id, signal_id, signal_type, cab_signal, handle_state, other;
  std::optional<double> km_post;  // as written, unit not applied
  bool km_post_decimal = false;   // the km cell had a decimal point (unit evidence)
  std::optional<double> distance_m, speed_kmh, limit_kmh, handle_level, pipe_kpa, cylinder_kpa,
      eq_res_kpa, eq_res2_kpa, rpm_current;
  std::optional<bool> neutral;
  std::optional<int> direction;
  std::optional<analysis::HandleMode> mode;
  std::span<const std::pair<std::string_view, std::string_view>> extra;
  // True when every view stays valid until RowSink::end returns (they point into the
  // decoded text or the column names); false when some point into per-row scratch
  // memory (quoted records, joined split 工况), valid only during row().
  bool stable = false;
};

class RowSink {
 public:
  virtual ~RowSink() = default;
  // Once, before the first row (or before end() for a file without rows): columns,
  // encoding and separator are final; `meta.km_unit` is "m" or "km" when fixed by the
  // option or the column name, "" when it will be decided from the values (§7). The
  // header is NOT final yet (header facts may follow records): read it in end().
  virtual void begin(const ParsedFile& meta) = 0;
  virtual void row(const RowView& r) = 0;
  // After the last row, with `meta.km_unit`, the header and the warnings final. Views of stable rows are valid
  // until this returns. Not called when the parse throws.
  virtual void end(const ParsedFile& meta) = 0;
};

// Parses like parse_lkj, handing rows to `sink` as they are read; returns the file's
// facts (columns, header, encoding, km_unit) with `rows` empty. Throws ParseError (and
// whatever the sink throws).
ParsedFile parse_lkj_stream(std::string_view bytes, const ParseOptions& options, RowSink& sink);

// The km-post value of a row in metres, given the file's unit ("m" or "km"): km are
// multiplied by 1000 and rounded to the millimetre.
double km_post_metres(double as_written, std::string_view km_unit);

}  // namespace ltd::ingest
