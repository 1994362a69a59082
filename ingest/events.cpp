#include "ingest/events.h"

#include <array>
#include <charconv>
#include <utility>

namespace ltd::ingest {
namespace {

// Vendor codes from /work/shared/design/lkj-records.md ("Vendor hex codes exist ...").
constexpr std::array<std::pair<int, std::string_view>, 9> kKnownEvents = {{
    {0xEB, "管压变化"},
    {0xE6, "速度变化"},
    {0xDB, "紧急制动"},
    {0xDC, "常用制动"},
    {0xDF, "缓解成功"},
    {0xE3, "机车工况变化"},
    {0xD0, "停车"},
    {0xD1, "开车"},
    {0xCE, "过信号机"},
}};

bool is_hex(char c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}

std::optional<int> parse_digits(std::string_view s, int base) {
  if (s.empty() || s.size() > (base == 16 ? 4u : 5u)) return std::nullopt;
  for (char c : s) {
    if (base == 16 ? !is_hex(c) : !(c >= '0' && c <= '9')) return std::nullopt;
  }
  int v = 0;
  std::from_chars(s.data(), s.data() + s.size(), v, base);
  if (v > 0xFFFF) return std::nullopt;
  return v;
}

std::string_view trim_spaces(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::string_view known_event_name(int code) {
  for (const auto& [c, name] : kKnownEvents) {
    if (c == code) return name;
  }
  return "";
}

std::optional<int> known_event_code(std::string_view name) {
  for (const auto& [c, n] : kKnownEvents) {
    if (n == name) return c;
  }
  return std::nullopt;
}

std::optional<int> parse_event_code(std::string_view text) {
  std::string_view s = trim_spaces(text);
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    return parse_digits(s.substr(2), 16);
  }
  if (s.size() > 1 && (s.back() == 'H' || s.back() == 'h')) {
    return parse_digits(trim_spaces(s.substr(0, s.size() - 1)), 16);
  }
  return parse_digits(s, 10);
}

namespace {

// lkj-records.md "Event names seen or reported", and the names of the public real
// export (tests/fixtures, shared/data/real-lkj).
constexpr std::string_view kEventNames[] = {
    "LKJ开始", "LKJ结束", "定量记录", "开车对标", "开车", "停车", "进站", "出站", "进站道岔",
    "出站道岔", "过信号机", "过站中心", "过机校正", "过机不校", "公里标突变", "过分相",
    "自动分相强断开始", "自动分相强断结束", "机车信号变化", "制式电平变化", "机车工况变化",
    "手柄级位变化", "速度变化", "限速变化", "临时限速开始", "临时限速结束", "管压变化",
    "闸缸压力变化", "均缸压力变化", "常用制动", "紧急制动", "卸载动作", "允许缓解", "缓解成功", "缓解",
    "检测列车管定压", "轮对空转", "轮对滑行", "防溜报警开始", "防溜报警结束", "报警开始",
    "报警结束", "定标键", "警惕键", "鸣笛开始", "鸣笛结束", "记录揭示", "揭示更新",
    "进入调车", "退出调车", "降级运行",
    // seen in the real export
    "A备B主", "A主B备", "A机、B机版本", "显示器版本", "模式状态", "防洪地段起点",
    "防洪地段终点", "各通道速度", "临时限速起点", "临时限速终点", "线路信息", "前端巡检1",
    "前端巡检2", "侧线选择", "支线选择", "里程增", "里程减", "揭示查询", "进出站", "事件",
    "车站号", "站号"};

constexpr std::string_view kAspects[] = {"绿", "绿灯", "绿黄", "绿黄灯", "黄", "黄灯", "黄2",
                                         "黄2灯", "双黄", "双黄灯", "红黄", "红黄灯", "红", "红灯",
                                         "白", "白灯", "灭灯", "无灯", "无码", "多灯"};

constexpr std::string_view kSignalTypes[] = {"进站", "出站", "通过", "预告", "进出站", "接近",
                                             "调车", "容许", "分割", "遮断", "复示", "驼峰"};

template <std::size_t N>
bool in(const std::string_view (&list)[N], std::string_view s) {
  for (std::string_view w : list)
    if (w == s) return true;
  return false;
}

}  // namespace

bool known_event(std::string_view name) { return in(kEventNames, trim_spaces(name)); }

bool known_cab_signal(std::string_view aspect) {
  std::string_view s = trim_spaces(aspect);
  if (s.ends_with("闪")) s.remove_suffix(std::string_view("闪").size());
  return in(kAspects, s);
}

bool known_signal_type(std::string_view type) { return in(kSignalTypes, trim_spaces(type)); }

}  // namespace ltd::ingest
