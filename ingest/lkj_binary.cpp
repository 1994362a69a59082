// Decoder of the LKJ on-board binary record. Sections (§) are those of
// docs/lkj-binary.md; read that first.
#include "ingest/lkj_binary.h"

#include "ingest/columns.h"

#include <array>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>

#include "ingest/lkj_fields.h"
#include "ingest/row_view.h"

namespace ltd::ingest {
namespace {

constexpr std::int64_t kMsPerDay = 86'400'000;
constexpr std::int64_t kHalfDayMs = kMsPerDay / 2;

// ---- §1 File layout
constexpr unsigned char kMagic0 = 0xB0, kMagic1 = 0xF0;
constexpr std::size_t kHeaderSize = 0x100;  // §2, magic included
constexpr std::size_t kFirstFrame = 0x110;  // after the 16-byte opaque block (§2.3)
constexpr std::size_t kTrailerSize = 2;     // §3: status byte + tag byte
static_assert(kFirstFrame == kHeaderSize + 16, "the header, then its 16-byte opaque block");

// ---- §4 Field encodings

// Value of a packed BCD byte (0..99), 0xFF when a nibble is above 9.
struct BcdTable {
  std::array<std::uint8_t, 256> v{};
  constexpr BcdTable() {
    for (int b = 0; b < 256; ++b)
      v[static_cast<std::size_t>(b)] =
          (b >> 4) < 10 && (b & 15) < 10 ? static_cast<std::uint8_t>((b >> 4) * 10 + (b & 15)) : 0xFF;
  }
};
constexpr BcdTable kBcd;

bool bcd_byte(unsigned char b) { return kBcd.v[b] != 0xFF; }

// ---- §5 Record types

// What a record does (§5, §6).
enum class Role : std::uint8_t {
  kRow,     // an event row of the exports
  kState,   // F1: the state snapshot, folded into the row it follows (§6)
  kSilent,  // no row in the exports; kept in the `extra` of the row it accompanies
};

// Body layouts after the code bytes (§5.1). T = time, K = km post, D = distance,
// S = speed, L = limit.
enum class Layout : std::uint8_t {
  kNone,   // no time (F1, D7, BF93)
  kT,      // T, then type-specific bytes
  kTkd,    // T K D, then type-specific bytes
  kTkdsl,  // T K D S L, then type-specific bytes
};

struct RecordType {
  std::uint16_t code;     // lead byte, or lead << 8 | second byte for two-byte codes
  std::uint8_t length;    // whole record without the trailer, code bytes included
  Role role;
  Layout layout;
  const char* name;       // event name as the exports write it ("" for silent / state)
};

// Every record type the sample holds (docs/lkj-binary.md §5.2), sorted by code
// (one-byte codes first: they are below 0x100).
constexpr RecordType kTypes[] = {
    {0xC2, 11, Role::kRow, Layout::kTkd, "公里标突变"},
    {0xC3, 4, Role::kRow, Layout::kT, "里程增"},
    {0xC5, 11, Role::kRow, Layout::kTkd, "过机不校"},
    {0xC6, 17, Role::kRow, Layout::kTkd, "过机校正"},
    {0xC7, 15, Role::kRow, Layout::kTkdsl, "过站中心"},
    {0xCC, 16, Role::kRow, Layout::kTkdsl, "道岔"},  // 进站道岔 / 出站道岔 (§5.3)
    {0xCE, 26, Role::kRow, Layout::kTkdsl, "过信号机"},  // or 进站 / 出站 / 进出站 (§5.3)
    {0xD0, 21, Role::kRow, Layout::kTkd, "停车"},
    {0xD1, 25, Role::kRow, Layout::kTkdsl, "开车"},
    {0xD7, 4, Role::kSilent, Layout::kNone, ""},
    {0xE0, 17, Role::kRow, Layout::kTkdsl, "机车信号变化"},
    {0xE1, 16, Role::kRow, Layout::kTkdsl, "制式电平变化"},
    {0xE3, 17, Role::kRow, Layout::kTkdsl, "机车工况变化"},
    {0xE6, 15, Role::kRow, Layout::kTkdsl, "速度变化"},
    {0xEB, 13, Role::kRow, Layout::kTkd, "管压变化"},
    {0xEC, 15, Role::kRow, Layout::kTkdsl, "限速变化"},
    {0xED, 39, Role::kRow, Layout::kTkd, "定量记录"},
    {0xEE, 13, Role::kRow, Layout::kTkd, "闸缸压力变化"},
    {0xEF, 15, Role::kRow, Layout::kTkd, "均缸压力变化"},
    {0xF1, 13, Role::kState, Layout::kNone, ""},
    {0xA810, 7, Role::kSilent, Layout::kT, ""},             // 重车 count (header 0x2A)
    {0xA811, 7, Role::kSilent, Layout::kT, ""},             // 空车 count (header 0x2C)
    {0xA815, 7, Role::kRow, Layout::kT, "辆数"},
    {0xA816, 7, Role::kRow, Layout::kT, "计长"},
    {0xA820, 14, Role::kRow, Layout::kT, "客货/本补"},
    {0xA827, 8, Role::kRow, Layout::kT, "总重"},
    {0xA829, 8, Role::kRow, Layout::kT, "载重"},
    {0xA887, 53, Role::kRow, Layout::kT, "A机、B机版本"},
    {0xA889, 17, Role::kRow, Layout::kT, "显示器版本"},
    {0xA903, 47, Role::kSilent, Layout::kT, ""},
    {0xA911, 45, Role::kSilent, Layout::kT, ""},
    {0xA987, 65, Role::kSilent, Layout::kT, ""},
    {0xA989, 23, Role::kSilent, Layout::kT, ""},
    {0xB102, 16, Role::kRow, Layout::kTkd, "临时限速开始"},
    {0xB103, 16, Role::kRow, Layout::kTkd, "临时限速结束"},
    {0xB110, 46, Role::kRow, Layout::kT, "记录揭示"},
    {0xB111, 14, Role::kRow, Layout::kTkd, "揭示查询"},
    {0xB112, 14, Role::kRow, Layout::kTkd, "揭示更新"},
    {0xB115, 16, Role::kRow, Layout::kTkd, "临时限速起点"},
    {0xB117, 16, Role::kSilent, Layout::kTkd, ""},
    {0xB403, 14, Role::kRow, Layout::kTkd, "A备B主"},
    {0xB455, 14, Role::kSilent, Layout::kT, ""},
    {0xB457, 11, Role::kSilent, Layout::kT, ""},
    {0xB458, 8, Role::kSilent, Layout::kT, ""},
    {0xB460, 8, Role::kSilent, Layout::kT, ""},
    {0xB461, 8, Role::kSilent, Layout::kT, ""},
    {0xB701, 14, Role::kRow, Layout::kTkd, "降级运行"},
    {0xB712, 13, Role::kRow, Layout::kTkd, "鸣笛开始"},
    {0xB713, 13, Role::kRow, Layout::kTkd, "鸣笛结束"},
    {0xB720, 16, Role::kRow, Layout::kTkd, "过分相"},
    {0xB753, 13, Role::kRow, Layout::kTkd, "自动分相强断"},  // + 开始 / 结束 (§5.3)
    {0xB765, 13, Role::kRow, Layout::kTkd, "防洪地段起点"},
    {0xB793, 18, Role::kRow, Layout::kTkdsl, "检测列车管定压"},
    {0xB801, 20, Role::kRow, Layout::kTkd, "开车对标"},
    {0xB810, 20, Role::kRow, Layout::kTkdsl, "支线选择"},
    {0xB811, 20, Role::kRow, Layout::kTkdsl, "侧线选择"},
    {0xB819, 16, Role::kRow, Layout::kTkd, "前端巡检1"},
    {0xB827, 16, Role::kRow, Layout::kTkdsl, "定标键"},
    {0xB868, 12, Role::kRow, Layout::kTkd, "模式状态"},
    {0xBA01, 7, Role::kSilent, Layout::kT, ""},
    {0xBA02, 12, Role::kSilent, Layout::kT, ""},
    {0xBE02, 11, Role::kRow, Layout::kT, "各通道速度"},
    {0xBF16, 7, Role::kSilent, Layout::kT, ""},
    {0xBF24, 15, Role::kRow, Layout::kT, "LKJ开始"},
    {0xBF85, 6, Role::kSilent, Layout::kT, ""},
    {0xBF90, 7, Role::kSilent, Layout::kT, ""},
    {0xBF93, 3, Role::kSilent, Layout::kNone, ""},
    {0xDA01, 18, Role::kRow, Layout::kTkd, "线路信息"},
};

constexpr bool sorted_by_code() {
  for (std::size_t i = 1; i < std::size(kTypes); ++i)
    if (kTypes[i - 1].code >= kTypes[i].code) return false;
  return true;
}
static_assert(sorted_by_code(), "kTypes must be sorted by code (binary search)");

// True for the types whose event is a header-only key (总重, 辆数, ...; ingest/columns.h),
// worked out once from the names.
bool fact_only_type(const RecordType& t) {
  static const auto kFactOnly = [] {
    std::array<bool, std::size(kTypes)> a{};
    for (std::size_t i = 0; i < std::size(kTypes); ++i)
      a[i] = header_only_key(header_key_for(kTypes[i].name));
    return a;
  }();
  return kFactOnly[static_cast<std::size_t>(&t - kTypes)];
}

// §3.1: lead bytes that open a two-byte code. Leads 0xA0..0xBF not seen are taken
// as two-byte too (every one seen is); 0xDA is the one two-byte lead above 0xBF.
bool two_byte_lead(unsigned char lead) { return (lead >= 0xA0 && lead <= 0xBF) || lead == 0xDA; }

// Code -> index + 1 into kTypes (0: unknown), one lookup per record.
struct TypeIndex {
  std::array<std::uint8_t, 65536> at{};
  constexpr TypeIndex() {
    static_assert(std::size(kTypes) < 255);
    for (std::size_t i = 0; i < std::size(kTypes); ++i)
      at[kTypes[i].code] = static_cast<std::uint8_t>(i + 1);
  }
};
constexpr TypeIndex kTypeIndex;  // built at compile time (64 KiB, read-only data)

const RecordType* find_type(std::uint16_t code) {
  const std::uint8_t i = kTypeIndex.at[code];
  return i ? &kTypes[i - 1] : nullptr;
}

std::string code_text(std::uint16_t code, bool two_bytes) {
  char buf[8];
  std::snprintf(buf, sizeof buf, two_bytes ? "0x%04X" : "0x%02X", code);
  return buf;
}

// The two hex digits of every byte value.
struct HexPairs {
  std::array<char, 512> c{};
  constexpr HexPairs() {
    const char* d = "0123456789ABCDEF";
    for (int b = 0; b < 256; ++b) {
      c[static_cast<std::size_t>(2 * b)] = d[b >> 4];
      c[static_cast<std::size_t>(2 * b + 1)] = d[b & 15];
    }
  }
};
constexpr HexPairs kHex;

void append_hex(std::string& out, const unsigned char* p, std::size_t n) {
  const std::size_t o = out.size();
  out.resize(o + 2 * n);
  char* w = out.data() + o;
  for (std::size_t i = 0; i < n; ++i) std::memcpy(w + 2 * i, &kHex.c[2u * p[i]], 2);
}

// Writes the decimal digits of v (two a step) to `out`; returns how many.
std::size_t decimal_digits(std::uint64_t v, char* out) {
  static constexpr char kPairs[] =
      "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
      "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
      "8081828384858687888990919293949596979899";
  char buf[24];
  std::size_t n = sizeof buf;
  while (v >= 100) {
    n -= 2;
    std::memcpy(buf + n, kPairs + 2 * (v % 100), 2);
    v /= 100;
  }
  if (v >= 10) {
    n -= 2;
    std::memcpy(buf + n, kPairs + 2 * v, 2);
  } else {
    buf[--n] = static_cast<char>('0' + v);
  }
  std::memcpy(out, buf + n, sizeof buf - n);
  return sizeof buf - n;
}

// Appends the decimal digits of v >= 0 (no allocation once `dst` has room).
void append_decimal(std::string& dst, std::int64_t v) {
  char buf[24];
  const std::size_t n = decimal_digits(static_cast<std::uint64_t>(v), buf);
  dst.append(buf, n);
}
void set_decimal(std::string& dst, std::int64_t v) {
  dst.clear();
  append_decimal(dst, v);
}

// §4.5 cab signal aspect, second byte of the two-byte cab field.
const char* cab_aspect(unsigned char b) {
  switch (b) {
    case 0x25:
      return "绿灯";
    case 0x26:
      return "绿黄";
    case 0x32:
      return "黄2";
    case 0x36:
      return "黄2闪";
    case 0x40:
      return "双黄";
    case 0x44:
      return "双黄闪";
    case 0x52:
      return "白灯";
    case 0x56:
      return "红黄";
  }
  return nullptr;
}

// §4.6 signal type, last byte of a four-byte signal field.
const char* signal_kind(unsigned char b) {
  switch (b) {
    case 0x01:
      return "进出站";
    case 0x02:
      return "出站";
    case 0x03:
      return "进站";
    case 0x04:
      return "通过";
    case 0x05:
      return "预告";
  }
  return nullptr;
}

// §4.4 the 工况 text of the handle byte and what it says (one table, built once).
struct HandleTexts {
  std::array<std::string, 256> text;
  std::array<HandleState, 256> state;
  std::array<bool, 256> parsed{};
  HandleTexts() {
    for (int b = 0; b < 256; ++b) {
      std::string s = (b & 0x01) ? "零" : "非";
      const bool power = (b & 0x10) != 0;
      if (b & 0x04)
        s += "后";
      else if ((b & 0x02) || power)
        s += "前";
      if (power) s += (b & 0x08) ? "制" : "牵";
      if (b == 0x01) s = "零";
      text[static_cast<std::size_t>(b)] = s;
      parsed[static_cast<std::size_t>(b)] =
          parse_handle_state(s, &state[static_cast<std::size_t>(b)]);
    }
  }
};
const HandleTexts& handle_texts() {
  static const HandleTexts t;
  return t;
}

// The carried state (§6): the last value of every column.
struct State {
  std::optional<double> km_m, dist_m, speed, limit, pipe, cyl, rpm, er1, er2;
};

class Decoder {
 public:
  Decoder(std::string_view bytes, const ParseOptions& options, RowSink& sink, BinaryStats* stats)
      : p_(reinterpret_cast<const unsigned char*>(bytes.data())),
        n_(bytes.size()),
        file_(options.file_name.empty() ? "<input>" : options.file_name),
        sink_(sink),
        stats_(stats ? stats : &own_stats_) {}

  ParsedFile run() {
    *stats_ = {};
    read_header();
    sink_.begin(meta_);
    read_frames();
    flush();
    sink_.end(meta_);
    return meta_;
  }

 private:
  [[noreturn]] void fail(std::size_t offset, const std::string& field, const std::string& why) {
    throw ParseError(file_, ParseError::AtByte{static_cast<std::int64_t>(offset)}, field, why);
  }

  [[gnu::always_inline]] void need(std::size_t offset, std::size_t len, const char* what) {
    if (offset + len > n_) [[unlikely]]
      truncated(offset, len, what);
  }
  [[noreturn]] void truncated(std::size_t offset, std::size_t len, const std::string& what) {
    fail(offset, what,
         "truncated: needs " + std::to_string(len) + " bytes, the file has " +
             std::to_string(n_ > offset ? n_ - offset : 0) + " left");
  }

  // ---- §4.1 packed BCD: big-endian, two digits a byte.
  // One table lookup a byte; the digits of a valid byte are at most 99 and an
  // invalid one reads 0xFF, so one test of the OR of all says whether any is bad.
  std::int64_t bcd(std::size_t offset, std::size_t len, const char* field) {
    need(offset, len, field);
    std::int64_t v = 0;
    unsigned any = 0;
    for (std::size_t i = 0; i < len; ++i) {
      const unsigned d = kBcd.v[p_[offset + i]];
      any |= d;
      v = v * 100 + d;
    }
    if (any & 0x80) [[unlikely]]
      not_bcd(offset, len, field);
    return v;
  }
  // The same with the length fixed at compile time (unrolled), for the fields of a
  // record: read_frames has checked that the whole frame is in the file, and every
  // field of §5.2 lies inside its record (BinaryRecord.EveryTypeReadsOnlyItsOwnBytes).
  template <std::size_t N>
  [[gnu::always_inline]] std::int64_t bcdn(std::size_t offset, const char* field) {
    const unsigned char* q = p_ + offset;
    std::int64_t v = 0;
    unsigned any = 0;
#pragma GCC unroll 4
    for (std::size_t i = 0; i < N; ++i) {
      const unsigned d = kBcd.v[q[i]];
      any |= d;
      v = v * 100 + d;
    }
    if (any & 0x80) [[unlikely]]
      not_bcd(offset, N, field);
    return v;
  }
  [[noreturn]] void not_bcd(std::size_t offset, std::size_t len, const char* field) {
    std::size_t i = 0;
    while (i + 1 < len && bcd_byte(p_[offset + i])) ++i;
    char hex[8];
    std::snprintf(hex, sizeof hex, "%02X", p_[offset + i]);
    fail(offset + i, field, std::string("not packed BCD: byte ") + hex);
  }

  // ---- §4.2 time of day HH MM SS.
  [[gnu::always_inline]] std::int64_t time_of_day_ms(std::size_t offset) {
    need(offset, 3, "time");
    const int hh = kBcd.v[p_[offset]], mm = kBcd.v[p_[offset + 1]], ss = kBcd.v[p_[offset + 2]];
    // One test for both: a byte that is no BCD reads as 0xFF, above every bound.
    if (hh > 23 || mm > 59 || ss > 59) [[unlikely]]
      bad_time(offset);
    return ((hh * 60 + mm) * 60 + ss) * 1000LL;
  }
  [[noreturn]] void bad_time(std::size_t offset) {
    const std::int64_t h = bcd(offset, 1, "time"), m = bcd(offset + 1, 1, "time"),
                       s = bcd(offset + 2, 1, "time");
    {
      char buf[16];
      std::snprintf(buf, sizeof buf, "%02lld:%02lld:%02lld", static_cast<long long>(h),
                    static_cast<long long>(m), static_cast<long long>(s));
      fail(offset, "time", std::string("not a time of day: ") + buf);
    }
  }

  // ---- §2 Header
  void read_header() {
    if (n_ < 2 || p_[0] != kMagic0 || p_[1] != kMagic1) fail(0, "magic", "not B0 F0");
    need(0, kFirstFrame, "header");
    meta_.encoding = "lkj-binary";
    meta_.separator = '\0';
    meta_.km_unit = "m";
    meta_.columns = {"时间", "事件",   "交路id", "公里标", "距离", "信号", "信号机", "信号类型", "速度",
                     "限速", "工况",   "管压",   "缸压",   "转速/电流", "均缸1", "均缸2", "其他"};
    analysis::TripHeader& h = meta_.header;
    // §2.1 start date and time.
    const std::int64_t yy = bcd(0x02, 1, "start date"), mo = bcd(0x03, 1, "start date"),
                       dd = bcd(0x04, 1, "start date");
    if (!util::valid_date(static_cast<int>(2000 + yy), static_cast<int>(mo), static_cast<int>(dd)))
      fail(0x02, "start date", "not a date");
    const std::int64_t tod = time_of_day_ms(0x05);
    char date[40];  // room for any int: GCC cannot see the valid_date bound above
    std::snprintf(date, sizeof date, "%04d-%02d-%02d", static_cast<int>(2000 + yy),
                  static_cast<int>(mo), static_cast<int>(dd));
    h.start_date = date;
    day_ = util::days_from_civil(2000 + yy, static_cast<unsigned>(mo), static_cast<unsigned>(dd));
    prev_tod_ = tod;
    char start[48];
    std::snprintf(start, sizeof start, "%s %02lld:%02lld:%02lld", date,
                  static_cast<long long>(tod / 3'600'000), static_cast<long long>(tod / 60'000 % 60),
                  static_cast<long long>(tod / 1000 % 60));
    fact("开车时间", start);
    // §2.2 train: four ASCII letters (blank-padded), a kind byte, four BCD digits.
    std::string train;
    for (std::size_t i = 0x0A; i < 0x0E; ++i)
      if (p_[i] > 0x20 && p_[i] < 0x7F) train.push_back(static_cast<char>(p_[i]));
    const std::int64_t train_digits = bcd(0x0F, 2, "train number");
    if (train_digits != 0 || !train.empty()) {  // zero and no letters = not given
      train += std::to_string(train_digits);
      h.train_number = train;
      fact("车次", train);
    }
    h.route = std::to_string(bcd(0x11, 1, "route"));
    fact("监控交路号", *h.route);
    const std::int64_t driver = bcd(0x18, 4, "driver");
    if (driver != 0) {
      h.driver_id = std::to_string(driver);
      fact("司机号", *h.driver_id);
    }
    const std::int64_t co = bcd(0x1C, 4, "co-driver");
    if (co != 0) {
      h.co_driver_id = std::to_string(co);
      fact("副司机", *h.co_driver_id);
    }
    // §2.2 formation facts; zero = not given.
    const std::int64_t gross = bcd(0x22, 3, "总重"), payload = bcd(0x25, 3, "载重");
    const std::int64_t passenger = bcd(0x28, 2, "客车"), loaded = bcd(0x2A, 2, "重车"),
                       empty = bcd(0x2C, 2, "空车"), cars = bcd(0x34, 2, "辆数"),
                       length10 = bcd(0x36, 2, "计长");
    if (gross > 0) h.gross_t = static_cast<double>(gross);
    if (payload > 0 || gross > 0) h.payload_t = static_cast<double>(payload);
    if (cars > 0) h.cars = static_cast<int>(cars);
    if (length10 > 0) h.length_units = static_cast<double>(length10) / 10.0;
    if (cars > 0) {
      h.passenger_cars = static_cast<int>(passenger);
      h.loaded_cars = static_cast<int>(loaded);
      h.empty_cars = static_cast<int>(empty);
    }
    fact("总重", std::to_string(gross));
    fact("载重", std::to_string(payload));
    fact("辆数", std::to_string(cars));
    char len[48];
    std::snprintf(len, sizeof len, "%lld.%lld", static_cast<long long>(length10 / 10),
                  static_cast<long long>(length10 % 10));
    fact("计长", len);
    fact("客车", std::to_string(passenger));
    fact("重车", std::to_string(loaded));
    fact("空车", std::to_string(empty));
    route_ = *h.route;
  }

  void fact(const char* key, std::string value) {
    meta_.header.facts.emplace_back(key, std::move(value));
  }

  // ---- §3 Frames
  // Length of the known frame at `at` (record + trailer), 0 when the bytes there are
  // not a known record whose time (if any) reads as one.
  std::size_t known_frame(std::size_t at) const {
    if (at >= n_) return 0;
    const unsigned char lead = p_[at];
    if (lead <= 0x99) return 0;
    const bool two = two_byte_lead(lead);
    if (two && at + 1 >= n_) return 0;
    const RecordType* t = find_type(two ? static_cast<std::uint16_t>(lead << 8 | p_[at + 1]) : lead);
    if (!t || at + t->length + kTrailerSize > n_) return 0;
    if (t->layout != Layout::kNone) {
      const std::size_t o = at + (two ? 2 : 1);
      for (std::size_t i = 0; i < 3; ++i)
        if (!bcd_byte(p_[o + i])) return 0;
      const int hh = (p_[o] >> 4) * 10 + (p_[o] & 15), mm = (p_[o + 1] >> 4) * 10 + (p_[o + 1] & 15),
                ss = (p_[o + 2] >> 4) * 10 + (p_[o + 2] & 15);
      if (hh > 23 || mm > 59 || ss > 59) return 0;
    }
    return t->length + kTrailerSize;
  }

  // §3.3: the padding after the last frame: one filler byte (0x0D seen; 0x00, 0xFF
  // taken too) repeated to the end.
  bool padding_from(std::size_t at) const {
    if (at >= n_) return true;
    const unsigned char f = p_[at];
    if (f != 0x0D && f != 0x00 && f != 0xFF) return false;
    for (std::size_t i = at; i < n_; ++i)
      if (p_[i] != f) return false;
    return true;
  }

  // A known record at `at` that the end of the file cuts (a truncated last frame).
  bool cut_known_frame(std::size_t at) const {
    if (at >= n_ || p_[at] <= 0x99) return false;
    const bool two = two_byte_lead(p_[at]);
    if (two && at + 1 >= n_) return true;
    const RecordType* t =
        find_type(two ? static_cast<std::uint16_t>(p_[at] << 8 | p_[at + 1]) : p_[at]);
    return t && at + t->length + kTrailerSize > n_;
  }

  // §3.4: where frames make sense again after an unknown record at `at`: the first
  // offset from which kResyncFrames known frames follow one another (or reach the
  // end, the padding or a known frame the end cuts, refused next as truncated).
  // npos when there is none.
  std::size_t resync(std::size_t at) const {
    constexpr int kResyncFrames = 3;
    for (std::size_t j = at + 1; j < n_; ++j) {
      std::size_t k = j;
      int ok = 0;
      while (ok < kResyncFrames) {
        const std::size_t len = known_frame(k);
        if (len == 0) {
          if (ok > 0 && cut_known_frame(k)) ok = kResyncFrames;
          break;
        }
        k += len;
        ++ok;
        if (padding_from(k)) {
          ok = kResyncFrames;
          break;
        }
      }
      if (ok == kResyncFrames) return j;
    }
    return std::string::npos;
  }

  void read_frames() {
    std::size_t at = kFirstFrame;
    if (padding_from(at)) fail(at, "record", "the file holds no records");
    while (at < n_) {
      const unsigned char lead = p_[at];
      // Codes are above 0x99; of the fillers only 0xFF is (§3.3).
      if ((lead <= 0x99 || lead == 0xFF) && padding_from(at)) break;
      const bool two = two_byte_lead(lead);
      const std::uint16_t code =
          two && at + 1 < n_ ? static_cast<std::uint16_t>(lead << 8 | p_[at + 1]) : lead;
      const RecordType* t = lead > 0x99 ? find_type(code) : nullptr;
      ++stats_->records;
      if (!t) {
        unknown(at, code, two && lead > 0x99);
        continue;
      }
      if (at + t->length + kTrailerSize > n_)
        truncated(at, t->length + kTrailerSize, code_text(code, two) + " record");
      record(*t, at, two ? 2 : 1);
      at += t->length + kTrailerSize;
    }
  }

  // §3.4 a record of a type not in the table: kept as a row named by its code.
  void unknown(std::size_t& at, std::uint16_t code, bool two) {
    const std::size_t next = resync(at);
    if (next == std::string::npos) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "%02X", p_[at]);
      fail(at, "record",
           std::string("unknown record type (lead byte ") + hex +
               ") and no known record follows it");
    }
    const bool coded = p_[at] > 0x99;
    const std::string label = coded ? code_text(code, two) : code_text(p_[at], false);
    ++stats_->unknown;
    bool found = false;
    for (auto& [k, c] : stats_->unknown_types)
      if (k == label) {
        ++c;
        found = true;
      }
    if (!found) stats_->unknown_types.emplace_back(label, 1);
    flush();
    f1_applies_ = false;  // what an unknown record carries is unknown
    Row& r = open_row({}, label);
    r.v.event_code = coded ? code : p_[at];
    // Its time when the bytes after the code read as one; else the time so far.
    const std::size_t w = coded && two ? 2u : 1u;
    if (at + w + 3 <= next) {
      bool is_time = true;
      for (std::size_t i = 0; i < 3; ++i) is_time = is_time && bcd_byte(p_[at + w + i]);
      if (is_time) {
        const int hh = (p_[at + w] >> 4) * 10 + (p_[at + w] & 15);
        const int mm = (p_[at + w + 1] >> 4) * 10 + (p_[at + w + 1] & 15);
        const int ss = (p_[at + w + 2] >> 4) * 10 + (p_[at + w + 2] & 15);
        if (hh < 24 && mm < 60 && ss < 60) set_time(at + w);
      }
    }
    r.v.time_ms = now_ms_;
    carry_into(r, /*km=*/false);
    r.other.clear();
    append_hex(r.other, p_ + at, next - at);
    at = next;
  }

  // ---- §5 / §6 rows and the carried state
  // The row being built: its RowView (numbers, and views of static names) and the
  // storage of the views built at flush() (texts made for this row).
  struct Row {
    bool open = false;
    bool fact_only = false;  // a header-only key's record: a trip fact, handed over as no row
    RowView v;
    std::string event, cab, signal_id, signal_type, other;  // dynamic texts
    bool dyn_event = false, dyn_cab = false, dyn_type = false;
    unsigned char handle = 0;
    bool has_handle = false;
    // Silent records kept with the row: key and hex in `extra_text`, as spans.
    std::string extra_text;
    std::vector<std::array<std::size_t, 4>> extra;  // key pos, len, value pos, len
    bool own_speed = false, own_pipe = false, own_cyl = false;  // carried by the record itself
  };

  Row& open_row(std::string_view fixed_event, std::string_view dynamic_event = {}) {
    Row& r = row_;
    r.open = true;
    r.fact_only = false;
    // What carry_into / the record do not always set (the rest they overwrite).
    RowView& v = r.v;
    v.event_code.reset();
    v.km_post.reset();
    v.distance_m.reset();
    v.signal_type = v.cab_signal = v.handle_state = {};
    v.eq_res_kpa.reset();
    v.eq_res2_kpa.reset();
    v.neutral.reset();
    v.direction.reset();
    v.mode.reset();
    v.extra = {};
    r.v.line = stats_->records;  // §3: the record's ordinal
    r.v.event_name = fixed_event;
    r.v.route_id = route_;
    r.dyn_event = !dynamic_event.empty();
    if (r.dyn_event) r.event.assign(dynamic_event);
    r.dyn_cab = r.dyn_type = r.has_handle = false;
    r.signal_id.clear();
    r.other.clear();
    r.extra.clear();
    r.extra_text.clear();
    r.own_speed = r.own_pipe = r.own_cyl = false;
    // Silent records met before any row go to the first one.
    if (!waiting_extra_.empty()) {
      for (const auto& [key, hex] : waiting_extra_) add_extra(key, hex);
      waiting_extra_.clear();
    }
    return r;
  }

  // The columns every row repeats (§6): speed, limit, pipe, cylinder, rpm, and the
  // km post / distance of records that carry them.
  void carry_into(Row& r, bool km) {
    if (km) {
      r.v.km_post = state_.km_m;
      r.v.distance_m = state_.dist_m;
    }
    r.v.speed_kmh = state_.speed;
    r.v.limit_kmh = state_.limit;
    r.v.pipe_kpa = state_.pipe;
    r.v.cylinder_kpa = state_.cyl;
    r.v.rpm_current = state_.rpm;
  }

  [[gnu::always_inline]] void set_time(std::size_t offset) {
    const std::int64_t tod = time_of_day_ms(offset);
    // §7: a clock more than half a day behind the previous record is the next day.
    if (tod < prev_tod_ - kHalfDayMs) ++day_;
    prev_tod_ = tod;
    now_ms_ = day_ * kMsPerDay + tod;
  }

  double pressure(std::size_t offset, const char* field) {
    return static_cast<double>(bcdn<2>(offset, field));
  }

  void handle_into(Row& r, std::size_t offset) {
    // §4.4: second byte: bit 0 零, bit 1 前, bit 2 后 (inferred), 0x10 牵, 0x18 制.
    need(offset, 2, "工况");
    r.handle = p_[offset + 1];
    r.has_handle = true;
  }

  void cab_into(Row& r, std::size_t offset) {
    need(offset, 2, "信号");
    const char* a = cab_aspect(p_[offset + 1]);
    if (a) {
      r.v.cab_signal = a;
    } else {
      r.cab = "0x";
      append_hex(r.cab, p_ + offset, 2);
      r.dyn_cab = true;
    }
  }

  void signal_into(Row& r, std::size_t offset) {
    set_decimal(r.signal_id, bcdn<3>(offset, "信号机"));
    need(offset + 3, 1, "信号类型");
    const char* k = signal_kind(p_[offset + 3]);
    if (k) {
      r.v.signal_type = k;
    } else {
      r.signal_type = "0x";
      append_hex(r.signal_type, p_ + offset + 3, 1);
      r.dyn_type = true;
    }
  }

  void add_extra(std::string_view key, std::string_view hex) {
    std::string& t = row_.extra_text;
    const std::size_t k = t.size();
    t.append(key);
    const std::size_t h = t.size();
    t.append(hex);
    row_.extra.push_back({k, key.size(), h, hex.size()});
  }

  // A silent record kept as ("0xBA01@offset", hex of the frame) in a row's extra.
  void keep_raw(std::size_t at, std::size_t len, std::uint16_t code, bool two) {
    (void)code;  // the frame's first bytes are its code
    char key[32];
    std::size_t n = 0;
    key[n++] = '0';
    key[n++] = 'x';
    std::memcpy(key + n, &kHex.c[2u * p_[at]], 2);
    n += 2;
    if (two) {
      std::memcpy(key + n, &kHex.c[2u * p_[at + 1]], 2);
      n += 2;
    }
    key[n++] = '@';
    n += decimal_digits(at, key + n);
    if (row_.open) {
      std::string& t = row_.extra_text;
      const std::size_t k = t.size();
      t.append(key, n);
      const std::size_t h = t.size();
      append_hex(t, p_ + at, len);
      row_.extra.push_back({k, n, h, t.size() - h});
    } else {
      std::string hex;
      append_hex(hex, p_ + at, len);
      waiting_extra_.emplace_back(std::string(key, n), std::move(hex));
    }
  }

  void record(const RecordType& t, std::size_t at, std::size_t w) {
    const bool two = w == 2;
    const std::size_t b = at + w;  // body
    if (t.layout != Layout::kNone) set_time(b);
    const std::size_t after_t = b + 3, after_tkd = b + 10, after_tkdsl = b + 14;
    if (t.layout == Layout::kTkd || t.layout == Layout::kTkdsl) {
      // §4.3 km post (4 bytes, metres) and distance to the next signal (3 bytes, m).
      state_.km_m = static_cast<double>(bcdn<4>(b + 3, "公里标"));
      state_.dist_m = static_cast<double>(bcdn<3>(b + 7, "距离"));
    }
    if (t.layout == Layout::kTkdsl) {
      state_.speed = static_cast<double>(bcdn<2>(b + 10, "速度"));
      state_.limit = static_cast<double>(bcdn<2>(b + 12, "限速"));
    }
    if (t.role == Role::kState) {  // F1 (§6.1): S L P C R X
      state_.speed = static_cast<double>(bcdn<2>(b, "速度"));
      state_.limit = static_cast<double>(bcdn<2>(b + 2, "限速"));
      state_.pipe = pressure(b + 4, "管压");
      state_.cyl = pressure(b + 6, "缸压");
      state_.rpm = static_cast<double>(bcdn<2>(b + 8, "转速/电流"));
      const std::int64_t x = bcdn<2>(b + 10, "F1 last field");
      // §6.1: the snapshot completes the row of the record just before it; the
      // values that record carries itself stay.
      if (row_.open && f1_applies_) {
        const auto speed = row_.v.speed_kmh, limit = row_.v.limit_kmh;
        const auto pipe = row_.v.pipe_kpa, cyl = row_.v.cylinder_kpa;
        carry_into(row_, false);
        if (row_.own_speed) row_.v.speed_kmh = speed, row_.v.limit_kmh = limit;
        if (row_.own_pipe) row_.v.pipe_kpa = pipe;
        if (row_.own_cyl) row_.v.cylinder_kpa = cyl;
      }
      if (x != 0) keep_raw(at, t.length + kTrailerSize, t.code, false);
      return;
    }
    const bool after_signal = f1_applies_ && row_.open && row_.v.event_code == 0xCE;
    f1_applies_ = t.role == Role::kRow;
    if (t.role == Role::kSilent) {
      ++stats_->silent;
      // §5.3 BA02 after a station signal (进站 / 出站 / 进出站): its number.
      if (t.code == 0xBA02 && after_signal && row_.v.signal_type != "通过" &&
          row_.v.signal_type != "预告") {
        row_.other = "id=" + row_.signal_id;
        row_.signal_id = std::to_string(bcdn<2>(after_t + 3, "信号机"));
      }
      keep_raw(at, t.length + kTrailerSize, t.code, two);
      return;
    }
    flush();
    Row& r = open_row(t.name);
    r.fact_only = fact_only_type(t);
    r.v.event_code = t.code;
    r.v.time_ms = now_ms_;
    const bool km = t.layout == Layout::kTkd || t.layout == Layout::kTkdsl;
    auto raw_other = [&](std::size_t from) {
      if (at + t.length > from) append_hex(r.other, p_ + from, at + t.length - from);
    };
    // §5.3 what each type adds to the common fields.
    switch (t.code) {
      case 0xEB:
        state_.pipe = pressure(after_tkd, "管压");
        r.own_pipe = true;
        break;
      case 0xEE:
        state_.cyl = pressure(after_tkd, "缸压");
        r.own_cyl = true;
        break;
      case 0xEF:
        state_.er1 = pressure(after_tkd, "均缸1");
        state_.er2 = pressure(after_tkd + 2, "均缸2");
        r.v.eq_res_kpa = state_.er1;
        r.v.eq_res2_kpa = state_.er2;
        break;
      case 0xED:  // 定量记录: S L cab H P C E1 E2 X, then 8 bytes
        state_.speed = static_cast<double>(bcdn<2>(after_tkd, "速度"));
        state_.limit = static_cast<double>(bcdn<2>(after_tkd + 2, "限速"));
        cab_into(r, after_tkd + 4);
        handle_into(r, after_tkd + 6);
        state_.pipe = pressure(after_tkd + 8, "管压");
        state_.cyl = pressure(after_tkd + 10, "缸压");
        state_.er1 = pressure(after_tkd + 12, "均缸1");
        state_.er2 = pressure(after_tkd + 14, "均缸2");
        r.v.eq_res_kpa = state_.er1;
        r.v.eq_res2_kpa = state_.er2;
        raw_other(after_tkd + 16);
        break;
      case 0xE0:
        cab_into(r, after_tkdsl);
        break;
      case 0xE3:
        handle_into(r, after_tkdsl);
        break;
      case 0xB720:  // 过分相: 2 bytes, then 工况
        append_hex(r.other, p_ + after_tkd, 2);
        handle_into(r, after_tkd + 2);
        break;
      case 0xCE: {  // the signal passed, the next one, cab signal, 1 byte
        signal_into(r, after_tkdsl);
        const unsigned char kind = p_[after_tkdsl + 3];
        if (kind == 0x01 || kind == 0x02 || kind == 0x03) r.v.event_name = signal_kind(kind);
        cab_into(r, after_tkdsl + 8);
        r.other.assign("next=");
        append_decimal(r.other, bcdn<3>(after_tkdsl + 4, "next signal"));
        break;
      }
      case 0xD0:  // 停车: signal, cab signal, pipe, cylinder (no speed field)
        signal_into(r, after_tkd);
        cab_into(r, after_tkd + 4);
        own_pressures(r, after_tkd + 6);
        break;
      case 0xD1:  // 开车: signal, cab signal, pipe, cylinder
        signal_into(r, after_tkdsl);
        cab_into(r, after_tkdsl + 4);
        own_pressures(r, after_tkdsl + 6);
        break;
      case 0xB819:  // 前端巡检1: the signal ahead
        signal_into(r, after_tkd);
        break;
      case 0xB801:  // 开车对标: signal, pipe, cylinder
        signal_into(r, after_tkd);
        own_pressures(r, after_tkd + 4);
        break;
      case 0xB810:
      case 0xB811:  // 支线选择 / 侧线选择: cab signal, 2 bytes
        cab_into(r, after_tkdsl);
        append_hex(r.other, p_ + after_tkdsl + 2, 2);
        break;
      case 0xCC:
        need(after_tkdsl, 1, "道岔");
        r.v.event_name = p_[after_tkdsl] == 0x01 ? "进站道岔"
                  : p_[after_tkdsl] == 0x02 ? "出站道岔"
                                            : "道岔";
        break;
      case 0xB753:
        need(after_tkd, 1, "自动分相强断");
        r.v.event_name = p_[after_tkd] == 0x01 ? "自动分相强断开始" : "自动分相强断结束";
        break;
      case 0xB712:
      case 0xB713:
        set_decimal(r.other, bcdn<1>(after_tkd, "鸣笛"));
        break;
      case 0xB793:  // the standard pressure
        set_decimal(r.other, bcdn<2>(after_tkdsl, "定压"));
        break;
      case 0xB111:
      case 0xB112:
        set_decimal(r.other, bcdn<2>(after_tkd, "揭示数"));
        break;
      case 0xDA01:
        set_decimal(r.other, bcdn<3>(after_tkd, "线路号"));
        break;
      case 0xBE02: {  // the three speed channels
        r.other = std::to_string(bcdn<2>(after_t, "速度通道")) + ";" +
                  std::to_string(bcdn<2>(after_t + 2, "速度通道")) + ";" +
                  std::to_string(bcdn<2>(after_t + 4, "速度通道"));
        break;
      }
      case 0xA827:
      case 0xA829:
        set_decimal(r.other, bcdn<3>(after_t, t.name));
        break;
      case 0xA815:
        set_decimal(r.other, bcdn<2>(after_t, t.name));
        break;
      case 0xA816: {
        const std::int64_t v = bcdn<2>(after_t, t.name);
        r.other = std::to_string(v / 10) + "." + std::to_string(v % 10);
        break;
      }
      case 0xA820:
        set_decimal(r.other, bcdn<2>(after_t + 7, "车次"));
        break;
      case 0xBF24:  // LKJ开始: no column values (§6)
        raw_other(after_t);
        r.v.speed_kmh = r.v.limit_kmh = r.v.pipe_kpa = r.v.cylinder_kpa = r.v.rpm_current =
            std::nullopt;
        r.v.time_ms = now_ms_;
        return;
      default:
        raw_other(t.layout == Layout::kTkdsl ? after_tkdsl
                  : t.layout == Layout::kTkd ? after_tkd
                                             : after_t);
        break;
    }
    r.own_speed = r.own_speed || t.layout == Layout::kTkdsl;
    carry_into(r, km);
  }

  void own_pressures(Row& r, std::size_t offset) {
    state_.pipe = pressure(offset, "管压");
    state_.cyl = pressure(offset + 2, "缸压");
    r.own_pipe = r.own_cyl = true;
  }

  // Hands the open row to the sink (after the F1 snapshot that may follow it).
  void flush() {
    if (!row_.open) return;
    Row& r = row_;
    RowView& v = r.v;
    if (r.dyn_event) v.event_name = r.event;
    // A record of a header-only key (总重, 辆数, 计长, 客货/本补, ...) is a trip fact, as
    // the text parser reads its export's row (docs/lkj-format.md): its value is in the
    // header block (§3), so it is no row.
    if (r.fact_only) {
      r.open = false;
      return;
    }
    if (r.dyn_cab) v.cab_signal = r.cab;
    if (r.dyn_type) v.signal_type = r.signal_type;
    v.signal_id = r.signal_id;
    v.other = r.other;
    if (r.has_handle) {
      const HandleTexts& h = handle_texts();
      v.handle_state = h.text[r.handle];
      if (h.parsed[r.handle]) {
        v.neutral = h.state[r.handle].neutral;
        v.direction = h.state[r.handle].direction;
        v.mode = h.state[r.handle].mode;
      }
    }
    if (!r.extra.empty()) {
      extra_views_.clear();
      const std::string_view t = r.extra_text;
      for (const auto& e : r.extra)
        extra_views_.emplace_back(t.substr(e[0], e[1]), t.substr(e[2], e[3]));
      v.extra = extra_views_;
    }
    v.stable = false;
    ++stats_->rows;
    sink_.row(v);
    r.open = false;
  }

  const unsigned char* p_;
  std::size_t n_;
  std::string file_;
  RowSink& sink_;
  BinaryStats own_stats_;
  BinaryStats* stats_;
  ParsedFile meta_;
  std::string route_;
  State state_;
  Row row_;
  std::vector<std::pair<std::string, std::string>> waiting_extra_;
  std::vector<std::pair<std::string_view, std::string_view>> extra_views_;
  std::int64_t day_ = 0, prev_tod_ = 0, now_ms_ = 0;
  bool f1_applies_ = false;  // the record before was the open row's (§6.1)
};

// Collects rows into a ParsedFile (decode_lkj).
class CollectSink final : public RowSink {
 public:
  explicit CollectSink(ParsedFile& out) : out_(out) {}
  void begin(const ParsedFile&) override {}
  void row(const RowView& v) override { fill_record_row(v, out_.rows.emplace_back()); }
  void end(const ParsedFile&) override {}

 private:
  ParsedFile& out_;
};

}  // namespace

std::vector<std::pair<std::uint16_t, int>> lkj_binary_record_types() {
  std::vector<std::pair<std::uint16_t, int>> out;
  for (const RecordType& t : kTypes) out.emplace_back(t.code, t.length);
  return out;
}

bool is_lkj_binary(std::string_view bytes) {
  return bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == kMagic0 &&
         static_cast<unsigned char>(bytes[1]) == kMagic1;
}

ParsedFile decode_lkj_binary_stream(std::string_view bytes, const ParseOptions& options,
                                    RowSink& sink, BinaryStats* stats) {
  return Decoder(bytes, options, sink, stats).run();
}

ParsedFile decode_lkj_binary(std::string_view bytes, const ParseOptions& options,
                             BinaryStats* stats) {
  ParsedFile rows;
  CollectSink sink(rows);
  ParsedFile meta = decode_lkj_binary_stream(bytes, options, sink, stats);
  meta.rows = std::move(rows.rows);
  return meta;
}

}  // namespace ltd::ingest
