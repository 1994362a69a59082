#include "ingest/columns.h"

#include <array>
#include <utility>

namespace ltd::ingest {
namespace {

struct ColumnAlias {
  std::string_view name;  // normalised (lowercase ASCII)
  Column column;
};

// First English entry of each column is its canonical alias.
constexpr std::array kColumnAliases = {
    ColumnAlias{"seq", Column::kSeq},
    ColumnAlias{"序号", Column::kSeq},
    ColumnAlias{"no", Column::kSeq},
    ColumnAlias{"time", Column::kTime},
    ColumnAlias{"时间", Column::kTime},
    ColumnAlias{"event", Column::kEvent},
    ColumnAlias{"事件", Column::kEvent},
    ColumnAlias{"记录说明", Column::kEvent},
    ColumnAlias{"事件名称", Column::kEvent},
    ColumnAlias{"event_name", Column::kEvent},
    ColumnAlias{"route_id", Column::kRouteId},
    ColumnAlias{"交路id", Column::kRouteId},
    ColumnAlias{"交路号", Column::kRouteId},
    ColumnAlias{"km_post", Column::kKmPost},
    ColumnAlias{"公里标", Column::kKmPost},
    ColumnAlias{"km_post_m", Column::kKmPost},
    ColumnAlias{"km_post_km", Column::kKmPost},
    ColumnAlias{"distance_m", Column::kDistance},
    ColumnAlias{"距离", Column::kDistance},
    ColumnAlias{"distance", Column::kDistance},
    ColumnAlias{"signal_id", Column::kSignalId},
    ColumnAlias{"信号机", Column::kSignalId},
    ColumnAlias{"signal_type", Column::kSignalType},
    ColumnAlias{"信号类型", Column::kSignalType},
    ColumnAlias{"signal", Column::kCabSignal},
    ColumnAlias{"信号", Column::kCabSignal},
    ColumnAlias{"cab_signal", Column::kCabSignal},
    ColumnAlias{"speed_kmh", Column::kSpeed},
    ColumnAlias{"速度", Column::kSpeed},
    ColumnAlias{"speed", Column::kSpeed},
    ColumnAlias{"limit_kmh", Column::kLimit},
    ColumnAlias{"限速", Column::kLimit},
    ColumnAlias{"limit", Column::kLimit},
    ColumnAlias{"speed_limit_kmh", Column::kLimit},
    ColumnAlias{"handle_state", Column::kHandleState},
    ColumnAlias{"工况", Column::kHandleState},
    ColumnAlias{"neutral", Column::kNeutral},
    ColumnAlias{"零位", Column::kNeutral},
    ColumnAlias{"direction", Column::kDirection},
    ColumnAlias{"前后", Column::kDirection},
    ColumnAlias{"traction_brake", Column::kTractionBrake},
    ColumnAlias{"牵制", Column::kTractionBrake},
    ColumnAlias{"handle_level", Column::kHandleLevel},
    ColumnAlias{"手柄级位", Column::kHandleLevel},
    ColumnAlias{"级位", Column::kHandleLevel},
    ColumnAlias{"pipe_kpa", Column::kPipe},
    ColumnAlias{"管压", Column::kPipe},
    ColumnAlias{"pipe", Column::kPipe},
    ColumnAlias{"cylinder_kpa", Column::kCylinder},
    ColumnAlias{"缸压", Column::kCylinder},
    ColumnAlias{"闸缸", Column::kCylinder},
    ColumnAlias{"cylinder", Column::kCylinder},
    ColumnAlias{"eq_res_kpa", Column::kEqRes},
    ColumnAlias{"均缸1", Column::kEqRes},
    ColumnAlias{"缸1", Column::kEqRes},
    ColumnAlias{"eq_res", Column::kEqRes},
    ColumnAlias{"eq_res2_kpa", Column::kEqRes2},
    ColumnAlias{"均缸2", Column::kEqRes2},
    ColumnAlias{"缸2", Column::kEqRes2},
    ColumnAlias{"eq_res2", Column::kEqRes2},
    ColumnAlias{"rpm_current", Column::kRpmCurrent},
    ColumnAlias{"转速/电流", Column::kRpmCurrent},
    ColumnAlias{"转速", Column::kRpmCurrent},
    ColumnAlias{"电流", Column::kRpmCurrent},
    ColumnAlias{"other", Column::kOther},
    ColumnAlias{"其他", Column::kOther},
    ColumnAlias{"其它", Column::kOther},
};

struct HeaderAlias {
  std::string_view name;
  HeaderKey key;
  std::string_view canon = {};  // canonical alias when the key is a group (kInfo, ...)
};

constexpr std::array kHeaderAliases = {
    HeaderAlias{"file_header", HeaderKey::kFileHeader},
    HeaderAlias{"文件头", HeaderKey::kFileHeader},
    HeaderAlias{"vendor", HeaderKey::kVendor},
    HeaderAlias{"厂家软件标志", HeaderKey::kVendor},
    HeaderAlias{"service", HeaderKey::kServiceRole},
    HeaderAlias{"客货/本补", HeaderKey::kServiceRole},
    HeaderAlias{"客货本补", HeaderKey::kServiceRole},
    HeaderAlias{"service_kind", HeaderKey::kServiceKind},
    HeaderAlias{"客货", HeaderKey::kServiceKind},
    HeaderAlias{"loco_role", HeaderKey::kLocoRole},
    HeaderAlias{"本补", HeaderKey::kLocoRole},
    HeaderAlias{"train", HeaderKey::kTrain},
    HeaderAlias{"车次", HeaderKey::kTrain},
    HeaderAlias{"train_number", HeaderKey::kTrain},
    HeaderAlias{"route", HeaderKey::kRouteMonitor},
    HeaderAlias{"监控交路号", HeaderKey::kRouteMonitor},
    HeaderAlias{"data_route", HeaderKey::kRouteData},
    HeaderAlias{"数据交路号", HeaderKey::kRouteData},
    HeaderAlias{"station", HeaderKey::kStation},
    HeaderAlias{"车站号", HeaderKey::kStation},
    HeaderAlias{"driver", HeaderKey::kDriverId},
    HeaderAlias{"司机号", HeaderKey::kDriverId},
    HeaderAlias{"driver_id", HeaderKey::kDriverId},
    HeaderAlias{"driver_name", HeaderKey::kDriverName},
    HeaderAlias{"司机名", HeaderKey::kDriverName},
    HeaderAlias{"co_driver", HeaderKey::kCoDriver},
    HeaderAlias{"副司机", HeaderKey::kCoDriver},
    HeaderAlias{"co_driver_id", HeaderKey::kCoDriver},
    HeaderAlias{"gross_t", HeaderKey::kGross},
    HeaderAlias{"总重", HeaderKey::kGross},
    HeaderAlias{"cars", HeaderKey::kCars},
    HeaderAlias{"辆数", HeaderKey::kCars},
    HeaderAlias{"length_units", HeaderKey::kLength},
    HeaderAlias{"计长", HeaderKey::kLength},
    HeaderAlias{"payload_t", HeaderKey::kPayload},
    HeaderAlias{"载重", HeaderKey::kPayload},
    HeaderAlias{"passenger_cars", HeaderKey::kPassengerCars},
    HeaderAlias{"客车", HeaderKey::kPassengerCars},
    HeaderAlias{"loaded_cars", HeaderKey::kLoadedCars},
    HeaderAlias{"重车", HeaderKey::kLoadedCars},
    HeaderAlias{"empty_cars", HeaderKey::kEmptyCars},
    HeaderAlias{"空车", HeaderKey::kEmptyCars},
    HeaderAlias{"loco_number", HeaderKey::kLocoNumber},
    HeaderAlias{"机车号", HeaderKey::kLocoNumber},
    HeaderAlias{"loco_type", HeaderKey::kLocoType},
    HeaderAlias{"机车型号", HeaderKey::kLocoType},
    HeaderAlias{"device", HeaderKey::kDevice},
    HeaderAlias{"装置号", HeaderKey::kDevice},
    HeaderAlias{"depot", HeaderKey::kDepot},
    HeaderAlias{"机务段", HeaderKey::kDepot},
    HeaderAlias{"start_station", HeaderKey::kStartStation},
    HeaderAlias{"起点站", HeaderKey::kStartStation},
    HeaderAlias{"end_station", HeaderKey::kEndStation},
    HeaderAlias{"终点站", HeaderKey::kEndStation},
    HeaderAlias{"date", HeaderKey::kStartDate},
    HeaderAlias{"开车日期", HeaderKey::kStartDate},
    HeaderAlias{"start_date", HeaderKey::kStartDate},
    HeaderAlias{"pipe_kpa", HeaderKey::kPipeStandard},
    HeaderAlias{"检测列车管定压", HeaderKey::kPipeStandard},
    HeaderAlias{"定压", HeaderKey::kPipeStandard},
    HeaderAlias{"pipe_standard_kpa", HeaderKey::kPipeStandard},
    HeaderAlias{"formation", HeaderKey::kFormation},
    HeaderAlias{"编组", HeaderKey::kFormation},
    HeaderAlias{"loco_type_change", HeaderKey::kLocoTypeChange},
    HeaderAlias{"机车型号修改", HeaderKey::kLocoTypeChange},
    // Vendor header keys seen in real exports (lkj-records.md), kept as facts only.
    HeaderAlias{"原轴轮径", HeaderKey::kInfo, "wheel_diameter"},
    HeaderAlias{"wheel_diameter", HeaderKey::kInfo, "wheel_diameter"},
    HeaderAlias{"备用轮径", HeaderKey::kInfo, "spare_wheel_diameter"},
    HeaderAlias{"spare_wheel_diameter", HeaderKey::kInfo, "spare_wheel_diameter"},
    HeaderAlias{"ic卡转储时间", HeaderKey::kInfo, "ic_card_dump_time"},
    HeaderAlias{"ic_card_dump_time", HeaderKey::kInfo, "ic_card_dump_time"},
    HeaderAlias{"操作端", HeaderKey::kOpeningInfo, "cab_end"},
    HeaderAlias{"cab_end", HeaderKey::kOpeningInfo, "cab_end"},
    HeaderAlias{"速度通道1", HeaderKey::kOpeningInfo, "speed_channel_1"},
    HeaderAlias{"speed_channel_1", HeaderKey::kOpeningInfo, "speed_channel_1"},
    HeaderAlias{"站号", HeaderKey::kOpeningInfo, "station_no"},
    HeaderAlias{"station_no", HeaderKey::kOpeningInfo, "station_no"},
    HeaderAlias{"工务线路信息", HeaderKey::kOpeningInfo, "line_info"},
    HeaderAlias{"line_info", HeaderKey::kOpeningInfo, "line_info"},
    HeaderAlias{"线路上下行", HeaderKey::kOpeningInfo, "line_up_down"},
    HeaderAlias{"line_up_down", HeaderKey::kOpeningInfo, "line_up_down"},
    HeaderAlias{"线路主三线", HeaderKey::kOpeningInfo, "line_main_third"},
    HeaderAlias{"line_main_third", HeaderKey::kOpeningInfo, "line_main_third"},
    HeaderAlias{"线路正反向", HeaderKey::kOpeningInfo, "line_sense"},
    HeaderAlias{"line_sense", HeaderKey::kOpeningInfo, "line_sense"},
    HeaderAlias{"重复公里标序号", HeaderKey::kOpeningInfo, "repeat_km_seq"},
    HeaderAlias{"repeat_km_seq", HeaderKey::kOpeningInfo, "repeat_km_seq"},
};

constexpr std::string_view kIdeoSpace = "\xE3\x80\x80";  // U+3000

std::string_view trim_all(std::string_view s) {
  for (;;) {
    const std::size_t before = s.size();
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) {
      s.remove_prefix(1);
    }
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
      s.remove_suffix(1);
    }
    if (s.starts_with(kIdeoSpace)) s.remove_prefix(3);
    if (s.ends_with(kIdeoSpace)) s.remove_suffix(3);
    if (s.size() == before) return s;
  }
}

std::string lower_ascii(std::string_view s) {
  std::string r(s);
  for (char& c : r) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return r;
}

}  // namespace

std::string normalize_name(std::string_view name, std::string* unit) {
  std::string_view s = trim_all(name);
  if (unit) unit->clear();
  // A trailing "(unit)" in ASCII or full-width parentheses.
  std::size_t open = std::string_view::npos, close_len = 0;
  if (s.ends_with(")")) {
    open = s.rfind('(');
    close_len = 1;
  } else if (s.ends_with("\xEF\xBC\x89")) {  // ）
    open = s.rfind("\xEF\xBC\x88");          // （
    close_len = 3;
  }
  if (open != std::string_view::npos && open > 0) {
    const std::size_t open_len = close_len;
    const std::string_view u = s.substr(open + open_len, s.size() - open - open_len - close_len);
    if (unit) *unit = lower_ascii(trim_all(u));
    s = trim_all(s.substr(0, open));
  }
  return lower_ascii(s);
}

Column column_for(std::string_view header_name, std::string* unit) {
  const std::string key = normalize_name(header_name, unit);
  for (const auto& a : kColumnAliases) {
    if (a.name == key) {
      if (unit && unit->empty()) {
        if (key == "km_post_m") unit->append("m");  // (append: GCC 12 -Wrestrict on =)
        if (key == "km_post_km") unit->append("km");
      }
      return a.column;
    }
  }
  return Column::kUnknown;
}

std::string_view column_alias(Column c) {
  if (c == Column::kUnknown) return "";
  for (const auto& a : kColumnAliases) {
    if (a.column == c) return a.name;
  }
  return "";
}

namespace {

const HeaderAlias* header_alias_for(std::string_view key) {
  const std::string k = normalize_name(key);
  for (const auto& a : kHeaderAliases) {
    if (a.name == k) return &a;
  }
  return nullptr;
}

}  // namespace

HeaderKey header_key_for(std::string_view key) {
  const HeaderAlias* a = header_alias_for(key);
  return a ? a->key : HeaderKey::kUnknown;
}

bool header_only_key(HeaderKey k) {
  switch (k) {
    case HeaderKey::kUnknown:
    case HeaderKey::kPipeStandard:
    case HeaderKey::kStation:
    case HeaderKey::kOpeningInfo:
      return false;
    default:
      return true;
  }
}

std::string_view header_key_alias(HeaderKey k) {
  if (k == HeaderKey::kUnknown) return "";
  for (const auto& a : kHeaderAliases) {
    if (a.key == k) return a.name;
  }
  return "";
}

std::string canonical_fact_key(std::string_view key) {
  const HeaderAlias* a = header_alias_for(key);
  if (a == nullptr) return std::string(trim_all(key));
  if (!a->canon.empty()) return std::string(a->canon);
  return std::string(header_key_alias(a->key));
}

}  // namespace ltd::ingest
