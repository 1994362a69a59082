#pragma once
// Typed content of one LKJ text export, as the parser produces it and the
// store keeps it. Units are those of the record (km/h, kPa), named so; km
// posts are converted to metres at parse time. See docs/lkj-format.md.
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace ltd::ingest {

// Trip header facts (文件头 block or header rows). Absent facts stay empty.
struct TripHeader {
  std::optional<std::string> train_number;     // 车次
  std::optional<std::string> driver_id;        // 司机号
  std::optional<std::string> driver_name;      // 司机名
  std::optional<std::string> co_driver_id;     // 副司机
  std::optional<std::string> loco_type;        // 机车型号
  std::optional<std::string> loco_number;      // 机车号
  std::optional<std::string> route;            // 监控交路号 / 数据交路号
  std::optional<std::string> service_kind;     // 客货: "freight" | "passenger"
  std::optional<std::string> loco_role;        // 本补: "main" | "assist"
  std::optional<std::string> device;           // 装置号
  std::optional<std::string> depot;            // 机务段
  std::optional<std::string> start_station;    // 起点站
  std::optional<std::string> end_station;      // 终点站
  std::optional<std::string> start_date;       // 开车日期, normalised YYYY-MM-DD
  std::optional<double> gross_t;               // 总重
  std::optional<int> cars;                     // 辆数
  std::optional<double> length_units;          // 计长 (1 unit = 11 m)
  std::optional<double> payload_t;             // 载重
  std::optional<int> loaded_cars, empty_cars, passenger_cars;  // 重车 / 空车 / 客车
  std::optional<double> pipe_standard_kpa;     // 定压 / 检测列车管定压
  std::optional<std::string> formation;        // optional explicit formation string
  // Every header fact as found (original key, value), recognised or not.
  std::vector<std::pair<std::string, std::string>> facts;
};

enum class HandleMode { Idle, Traction, Brake };

// One record row. Every column the export had is kept: recognised columns are
// typed below; the others go to `extra` (original header name, raw text).
struct RecordRow {
  std::int64_t line = 0;         // 1-based source line where the row starts
  std::optional<std::int64_t> seq;  // 序号
  std::int64_t time_ms = 0;      // local wall time, ms since 1970-01-01 00:00 of that local clock
  std::string event_name;        // 事件 as written (may be a code such as "0xEB" or "235")
  std::optional<int> event_code; // numeric code when the event is given as one
  std::optional<std::string> route_id;
  std::optional<double> km_post_m;
  std::optional<double> distance_m;   // to the next signal
  std::optional<std::string> signal_id, signal_type, cab_signal;
  std::optional<double> speed_kmh, limit_kmh;
  std::optional<std::string> handle_state;  // 工况 raw text (or split columns joined)
  std::optional<bool> neutral;       // 零位
  std::optional<int> direction;      // +1 前, -1 后, 0 unknown
  std::optional<HandleMode> mode;    // 牵 / 制 / neither
  std::optional<double> handle_level;  // 手柄级位 (percent as recorded)
  std::optional<double> pipe_kpa;      // 管压
  std::optional<double> cylinder_kpa;  // 缸压 / 闸缸
  std::optional<double> eq_res_kpa;    // 均缸1 / 缸1
  std::optional<double> eq_res2_kpa;   // 均缸2 / 缸2
  std::optional<double> rpm_current;   // 转速/电流
  std::optional<std::string> other;    // 其他
  std::vector<std::pair<std::string, std::string>> extra;
};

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
  TripHeader header;
  std::vector<RecordRow> rows;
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
// RecordRow except: text fields are views (empty = absent), `km_post` is the value as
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
  std::optional<HandleMode> mode;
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
