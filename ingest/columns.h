#pragma once
// Names of LKJ export columns and trip-header keys: Chinese names and English
// aliases, matched case-insensitively, ignoring surrounding whitespace and a unit
// suffix in parentheses ("速度(km/h)"). The tables are in docs/lkj-format.md.
#include <string>
#include <string_view>

namespace ltd::ingest {

enum class Column {
  kUnknown,  // kept in analysis::RecordRow::extra
  kSeq,
  kTime,
  kEvent,
  kRouteId,
  kKmPost,
  kDistance,
  kSignalId,
  kSignalType,
  kCabSignal,
  kSpeed,
  kLimit,
  kHandleState,
  kNeutral,
  kDirection,
  kTractionBrake,
  kHandleLevel,
  kPipe,
  kCylinder,
  kEqRes,
  kEqRes2,
  kRpmCurrent,
  kOther,
};

enum class HeaderKey {
  kUnknown,  // kept in analysis::TripHeader::facts only
  kFileHeader,
  kVendor,
  kServiceRole,
  kServiceKind,
  kLocoRole,
  kTrain,
  kRouteMonitor,
  kRouteData,
  kStation,
  kDriverId,
  kDriverName,
  kCoDriver,
  kGross,
  kCars,
  kLength,
  kPayload,
  kPassengerCars,
  kLoadedCars,
  kEmptyCars,
  kLocoNumber,
  kLocoType,
  kDevice,
  kDepot,
  kStartStation,
  kEndStation,
  kStartDate,
  kPipeStandard,
  kFormation,
  kLocoTypeChange,  // 机车型号修改: the type as corrected on board (wins over 机车型号)
  kInfo,            // a vendor header key kept in facts only, wherever it stands
  kOpeningInfo,     // a vendor key kept in facts only in the opening rows (else an event)
};

// True for keys that are only ever trip-header facts (总重, 车次, 机车号, ...): a row
// with such an event is a fact wherever it stands. The others (检测列车管定压, 定压,
// 车站号, 站号, 操作端, line facts ...) are facts only in the opening rows, before the
// train first moves, and ordinary events after.
bool header_only_key(HeaderKey k);

// Lookup key of a name: trimmed (ASCII and U+3000 spaces), a trailing "(...)" or
// "（...）" removed and returned lowercased in *unit (may be null), ASCII lowercased.
std::string normalize_name(std::string_view name, std::string* unit = nullptr);

// The column a header name denotes; *unit gets its parenthesised unit suffix, if any.
Column column_for(std::string_view header_name, std::string* unit = nullptr);
// English canonical alias of a column ("speed_kmh"), "" for kUnknown.
std::string_view column_alias(Column c);

// The trip-header fact a key denotes (kUnknown when not a known header key).
HeaderKey header_key_for(std::string_view key);
// English canonical alias of a header key ("train"), "" for kUnknown.
std::string_view header_key_alias(HeaderKey k);
// Canonical alias of a fact key, or the key itself (trimmed) when it is not known.
std::string canonical_fact_key(std::string_view key);

}  // namespace ltd::ingest
