// The LKJ binary record decoder (docs/lkj-binary.md): synthetic records built
// from the spec (carry-over, F1 snapshots, silent and unknown records, midnight,
// errors with byte offsets), the shared real sample against its CSV twin, and
// truncated / bit-flipped copies of it.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <filesystem>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "service/ingest/ingest_files.h"
#include "ingest/lkj_binary.h"
#include "ingest/lkj_fields.h"
#include "service/store/store.h"
#include "tests/store/store_proc_util.h"
#include "tests/store/store_test_util.h"

namespace fs = std::filesystem;
using ltd::ingest::BinaryStats;
using ltd::ingest::decode_lkj_binary;
using ltd::ingest::IngestStatus;
using ltd::ingest::ParsedFile;
using ltd::ingest::ParseError;
using ltd::analysis::RecordRow;
using ltd::store::Store;
namespace testutil = ltd::testutil;

namespace {

const fs::path kShared = fs::path(LTD_SOURCE_DIR) / ".." / "shared" / "data" / "real-lkj";
const fs::path kSampleBin = kShared / "1906_23501_2118982_001.0604";
const fs::path kSampleCsv = kShared / "1906_23501_2118982_001.csv";
const fs::path kFixtures = fs::path(LTD_SOURCE_DIR) / "tests" / "fixtures" / "lkj";

#define REQUIRE_SAMPLE()                                                                  \
  if (!fs::exists(kSampleBin) || !fs::exists(kSampleCsv))                                 \
  GTEST_SKIP() << "the shared real LKJ sample is not at " << kShared.string()             \
               << " (a checkout outside the workspace)"

constexpr std::int64_t kMsPerDay = 86'400'000;

// ---- A tiny encoder of the format as docs/lkj-binary.md describes it.
class Builder {
 public:
  using Bytes = std::vector<std::uint8_t>;

  static Bytes bcd(std::int64_t v, int n) {
    Bytes b(static_cast<std::size_t>(n));
    for (int i = n - 1; i >= 0; --i) {
      const int lo = static_cast<int>(v % 10);
      v /= 10;
      const int hi = static_cast<int>(v % 10);
      v /= 10;
      b[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(hi << 4 | lo);
    }
    return b;
  }
  static Bytes time(int h, int m, int s) { return cat({bcd(h, 1), bcd(m, 1), bcd(s, 1)}); }
  static Bytes cat(std::initializer_list<Bytes> parts) {
    Bytes out;
    for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
    return out;
  }
  // T K D: time, km post (m), distance (m).
  static Bytes tkd(int h, int m, int s, std::int64_t km, std::int64_t dist) {
    return cat({time(h, m, s), bcd(km, 4), bcd(dist, 3)});
  }

  // §2 header: start date and time, train, route, driver, formation.
  Builder(int y, int mo, int d, int h, int mi, int s) : bytes_(0x110, 0) {
    bytes_[0] = 0xB0;
    bytes_[1] = 0xF0;
    put(0x02, cat({bcd(y % 100, 1), bcd(mo, 1), bcd(d, 1), time(h, mi, s)}));
    put(0x0A, Bytes{0x20, 0x20, 0x20, 0x20});
    put(0x0E, Bytes{0x02});
    put(0x0F, bcd(3501, 2));
    put(0x11, bcd(5, 1));
    put(0x18, bcd(2118982, 4));
    put(0x22, bcd(1529, 3));
    put(0x25, bcd(392, 3));
    put(0x2A, bcd(49, 2));
    put(0x2C, bcd(1, 2));
    put(0x34, bcd(50, 2));
    put(0x36, bcd(624, 2));
  }
  void put(std::size_t at, const Bytes& b) {
    for (std::size_t i = 0; i < b.size(); ++i) bytes_[at + i] = b[i];
  }
  // One frame: the record and its two trailer bytes (§3). Returns its offset.
  std::size_t frame(const Bytes& record) {
    const std::size_t at = bytes_.size();
    bytes_.insert(bytes_.end(), record.begin(), record.end());
    bytes_.push_back(0x12);
    bytes_.push_back(static_cast<std::uint8_t>(0x10 + (frames_++ % 9)));
    return at;
  }
  std::size_t speed(int h, int m, int s, int km, int dist, int v, int limit) {  // E6
    return frame(cat({Bytes{0xE6}, tkd(h, m, s, km, dist), bcd(v, 2), bcd(limit, 2)}));
  }
  std::size_t pipe(int h, int m, int s, int km, int dist, int kpa) {  // EB
    return frame(cat({Bytes{0xEB}, tkd(h, m, s, km, dist), bcd(kpa, 2)}));
  }
  std::size_t cylinder(int h, int m, int s, int km, int dist, int kpa) {  // EE
    return frame(cat({Bytes{0xEE}, tkd(h, m, s, km, dist), bcd(kpa, 2)}));
  }
  std::size_t snapshot(int v, int limit, int pipe, int cyl, int rpm) {  // F1
    return frame(cat({Bytes{0xF1}, bcd(v, 2), bcd(limit, 2), bcd(pipe, 2), bcd(cyl, 2),
                      bcd(rpm, 2), bcd(0, 2)}));
  }
  std::size_t silent(int h, int m, int s) {  // BA01, no row in the exports
    return frame(cat({Bytes{0xBA, 0x01}, time(h, m, s), Bytes{0x00, 0x47}}));
  }
  std::string bytes(bool pad = true) const {
    std::string s(bytes_.begin(), bytes_.end());
    if (pad)
      while (s.size() % 16) s.push_back('\x0D');
    return s;
  }

 private:
  Bytes bytes_;
  int frames_ = 0;
};

std::int64_t ms(int y, int mo, int d, int h, int mi, int s) {
  return ltd::util::days_from_civil(y, static_cast<unsigned>(mo), static_cast<unsigned>(d)) *
             kMsPerDay +
         ((h * 60 + mi) * 60 + s) * 1000LL;
}

// The byte offset a decode refuses at, or nullopt when it decodes.
std::optional<std::int64_t> refused_at(const std::string& bytes, std::string* what = nullptr) {
  try {
    decode_lkj_binary(bytes);
    return std::nullopt;
  } catch (const ParseError& e) {
    if (what) *what = e.what();
    EXPECT_TRUE(e.byte_offset.has_value()) << e.what();
    return e.byte_offset.value_or(-1);
  }
}

}  // namespace

TEST(BinaryRecord, MagicIsTheOnlyDetection) {
  Builder b(2023, 6, 4, 10, 0, 0);
  b.speed(10, 0, 1, 1000, 500, 10, 80);
  EXPECT_TRUE(ltd::ingest::is_lkj_binary(b.bytes()));
  EXPECT_FALSE(ltd::ingest::is_lkj_binary("时间,事件\n"));
  EXPECT_FALSE(ltd::ingest::is_lkj_binary(std::string("\xB0", 1)));
}

TEST(BinaryRecord, HeaderFactsGoIntoTheTripHeader) {
  Builder b(2023, 6, 4, 17, 29, 1);
  b.speed(17, 29, 2, 0, 800, 0, 69);
  const ParsedFile f = decode_lkj_binary(b.bytes());
  EXPECT_EQ(f.encoding, "lkj-binary");
  EXPECT_EQ(f.km_unit, "m");
  EXPECT_EQ(f.header.start_date, "2023-06-04");
  EXPECT_EQ(f.header.train_number, "3501");
  EXPECT_EQ(f.header.driver_id, "2118982");
  EXPECT_EQ(f.header.route, "5");
  EXPECT_EQ(f.header.gross_t, 1529);
  EXPECT_EQ(f.header.payload_t, 392);
  EXPECT_EQ(f.header.cars, 50);
  EXPECT_EQ(f.header.loaded_cars, 49);
  EXPECT_EQ(f.header.empty_cars, 1);
  EXPECT_DOUBLE_EQ(*f.header.length_units, 62.4);
  EXPECT_FALSE(f.header.co_driver_id.has_value());  // zero = none
  ASSERT_EQ(f.rows.size(), 1u);
  EXPECT_EQ(f.rows[0].time_ms, ms(2023, 6, 4, 17, 29, 2));
}

TEST(BinaryRecord, FieldsCarryOverAndTheSnapshotCompletesTheRowBeforeIt) {
  Builder b(2023, 6, 4, 10, 0, 0);
  b.speed(10, 0, 1, 1000, 500, 10, 80);
  b.snapshot(10, 80, 600, 0, 0);  // completes the 速度变化 row: pipe 600
  b.pipe(10, 0, 2, 1010, 490, 580);
  b.snapshot(11, 80, 590, 0, 0);  // speed 11 for the 管压变化 row; its own 580 stays
  const std::size_t silent_at = b.silent(10, 0, 3);
  b.snapshot(12, 80, 570, 30, 0);  // after a silent record: the state only
  b.cylinder(10, 0, 4, 1020, 480, 50);
  BinaryStats st;
  const ParsedFile f = decode_lkj_binary(b.bytes(), {}, &st);
  ASSERT_EQ(f.rows.size(), 3u);
  const RecordRow &a = f.rows[0], &p = f.rows[1], &c = f.rows[2];
  EXPECT_EQ(a.event_name, "速度变化");
  EXPECT_EQ(a.event_code, 0xE6);
  EXPECT_EQ(a.km_post_m, 1000);
  EXPECT_EQ(a.distance_m, 500);
  EXPECT_EQ(a.speed_kmh, 10);
  EXPECT_EQ(a.pipe_kpa, 600);
  EXPECT_EQ(p.event_name, "管压变化");
  EXPECT_EQ(p.speed_kmh, 11);
  EXPECT_EQ(p.pipe_kpa, 580);
  EXPECT_EQ(p.cylinder_kpa, 0);
  ASSERT_EQ(p.extra.size(), 1u);  // the silent record, kept where it stood
  EXPECT_EQ(p.extra[0].first, "0xBA01@" + std::to_string(silent_at));
  EXPECT_EQ(p.extra[0].second, "BA011000030047" + std::string("12") + "14");
  EXPECT_EQ(c.event_name, "闸缸压力变化");
  EXPECT_EQ(c.speed_kmh, 12);
  EXPECT_EQ(c.limit_kmh, 80);
  EXPECT_EQ(c.pipe_kpa, 570);
  EXPECT_EQ(c.cylinder_kpa, 50);
  EXPECT_EQ(c.km_post_m, 1020);
  EXPECT_EQ(c.time_ms, ms(2023, 6, 4, 10, 0, 4));
  EXPECT_EQ(st.records, 7);
  EXPECT_EQ(st.rows, 3);
  EXPECT_EQ(st.silent, 1);
  EXPECT_EQ(st.unknown, 0);
}

TEST(BinaryRecord, TimesRollOverMidnightIntoTheNextDay) {
  Builder b(2023, 12, 31, 23, 59, 58);
  b.speed(23, 59, 59, 0, 0, 10, 80);
  b.speed(0, 0, 1, 10, 0, 12, 80);
  b.speed(0, 0, 0, 20, 0, 12, 80);  // a second back: same day, not a day forward
  const ParsedFile f = decode_lkj_binary(b.bytes());
  ASSERT_EQ(f.rows.size(), 3u);
  EXPECT_EQ(f.rows[0].time_ms, ms(2023, 12, 31, 23, 59, 59));
  EXPECT_EQ(f.rows[1].time_ms, ms(2024, 1, 1, 0, 0, 1));
  EXPECT_EQ(f.rows[2].time_ms, ms(2024, 1, 1, 0, 0, 0));
}

TEST(BinaryRecord, UnknownRecordTypesAreKeptAsRowsWithTheirBytes) {
  Builder b(2023, 6, 4, 10, 0, 0);
  b.speed(10, 0, 1, 1000, 500, 10, 80);
  const std::size_t at =
      b.frame(Builder::cat({{0xB2, 0xA1}, Builder::time(10, 0, 5), {0x11, 0x22, 0x33}}));
  b.speed(10, 0, 6, 1010, 490, 11, 80);
  b.speed(10, 0, 7, 1020, 480, 12, 80);
  b.speed(10, 0, 8, 1030, 470, 13, 80);
  BinaryStats st;
  const ParsedFile f = decode_lkj_binary(b.bytes(), {}, &st);
  ASSERT_EQ(f.rows.size(), 5u);
  const RecordRow& u = f.rows[1];
  EXPECT_EQ(u.event_name, "0xB2A1");
  EXPECT_EQ(u.event_code, 0xB2A1);
  EXPECT_EQ(u.time_ms, ms(2023, 6, 4, 10, 0, 5));
  EXPECT_EQ(u.other, "B2A1100005112233" + std::string("1211"));  // through its trailer
  EXPECT_EQ(u.speed_kmh, 10);                                      // carried
  EXPECT_EQ(f.rows[2].speed_kmh, 11);
  EXPECT_EQ(f.rows[4].km_post_m, 1030);
  EXPECT_EQ(st.unknown, 1);
  ASSERT_EQ(st.unknown_types.size(), 1u);
  EXPECT_EQ(st.unknown_types[0], std::make_pair(std::string("0xB2A1"), std::int64_t{1}));
  (void)at;
}

TEST(BinaryRecord, RefusalsNameTheByteOffset) {
  Builder b(2023, 6, 4, 10, 0, 0);
  b.speed(10, 0, 1, 1000, 500, 10, 80);
  const std::size_t second = b.speed(10, 0, 2, 1010, 490, 11, 80);
  const std::string good = b.bytes(false);
  std::string what;

  EXPECT_EQ(refused_at(std::string("\xB0\xF1", 2) + good.substr(2), &what), 0);
  EXPECT_NE(what.find("magic"), std::string::npos) << what;
  EXPECT_EQ(refused_at(good.substr(0, 0x80), &what), 0);  // header cut short
  EXPECT_NE(what.find("truncated"), std::string::npos) << what;
  EXPECT_EQ(refused_at(good.substr(0, 0x110), &what), 0x110);  // no records
  // The last frame cut: refused at its start, saying how much is missing.
  EXPECT_EQ(refused_at(good.substr(0, good.size() - 3), &what),
            static_cast<std::int64_t>(second));
  EXPECT_NE(what.find("truncated"), std::string::npos) << what;
  EXPECT_NE(what.find("byte " + std::to_string(second)), std::string::npos) << what;
  // A km post byte that is no BCD: refused at that byte.
  std::string bad = good;
  bad[second + 5] = '\x7A';
  EXPECT_EQ(refused_at(bad, &what), static_cast<std::int64_t>(second + 5));
  EXPECT_NE(what.find("公里标"), std::string::npos) << what;
  // 25:00:00 is no time of day.
  bad = good;
  bad[second + 1] = '\x25';
  EXPECT_EQ(refused_at(bad, &what), static_cast<std::int64_t>(second + 1));
  // The header's start date.
  bad = good;
  bad[0x03] = '\x13';
  EXPECT_EQ(refused_at(bad, &what), 0x02);
  // Padding is accepted; bytes after it are not padding.
  EXPECT_EQ(refused_at(good + std::string(7, '\x0D')), std::nullopt);
  EXPECT_EQ(refused_at(good + std::string(7, '\x00')), std::nullopt);
}

TEST(BinaryRecord, EveryTypeReadsOnlyItsOwnBytes) {
  // Each known type, alone as the last frame of an exactly sized heap buffer, its
  // body all 0x11 (valid BCD, time 11:11:11): it decodes (ASan would see a read past
  // the frame), and cut by one byte it is refused at its start.
  int decoded = 0;
  for (const auto& [code, length] : ltd::ingest::lkj_binary_record_types()) {
    SCOPED_TRACE(code);
    Builder b(2023, 6, 4, 11, 0, 0);
    Builder::Bytes rec(static_cast<std::size_t>(length), 0x11);
    std::size_t w = 1;
    if (code > 0xFF) {
      rec[0] = static_cast<std::uint8_t>(code >> 8);
      rec[1] = static_cast<std::uint8_t>(code & 0xFF);
      w = 2;
    } else {
      rec[0] = static_cast<std::uint8_t>(code);
    }
    ASSERT_GE(rec.size(), w);
    const std::size_t at = b.frame(rec);
    const std::string bytes = b.bytes(false);
    auto exact = std::make_unique<char[]>(bytes.size());
    std::memcpy(exact.get(), bytes.data(), bytes.size());
    std::string why;
    try {
      decode_lkj_binary(std::string_view(exact.get(), bytes.size()));
      ++decoded;
    } catch (const ParseError& e) {
      ADD_FAILURE() << e.what();
    }
    auto cut = std::make_unique<char[]>(bytes.size() - 1);
    std::memcpy(cut.get(), bytes.data(), bytes.size() - 1);
    try {
      decode_lkj_binary(std::string_view(cut.get(), bytes.size() - 1));
      ADD_FAILURE() << "a cut frame decoded";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.byte_offset, static_cast<std::int64_t>(at)) << e.what();
    }
  }
  EXPECT_EQ(decoded, static_cast<int>(ltd::ingest::lkj_binary_record_types().size()));
  EXPECT_EQ(decoded, 68);
}

// ---- The shared real sample and its CSV export.

namespace {

std::string text_or(const std::optional<std::string>& s) { return s.value_or(""); }

}  // namespace

TEST(BinaryRecord, SharedSampleIsTheSameTripAsItsCsvExport) {
  REQUIRE_SAMPLE();
  BinaryStats st;
  ltd::ingest::ParseOptions po;
  po.file_name = kSampleBin.string();
  const ParsedFile bin = decode_lkj_binary(testutil::read_all(kSampleBin), po, &st);
  ltd::ingest::ParseOptions pc;
  pc.file_name = kSampleCsv.string();
  const ParsedFile csv = ltd::ingest::parse_lkj(testutil::read_all(kSampleCsv), pc);

  // Header facts: the binary's header block against the CSV's header rows, as the
  // text parser reads them (总重, 载重, 辆数, 计长, 客货/本补 among the opening rows).
  EXPECT_EQ(bin.header.gross_t, csv.header.gross_t);
  EXPECT_EQ(bin.header.payload_t, csv.header.payload_t);
  EXPECT_EQ(bin.header.cars, csv.header.cars);
  ASSERT_TRUE(bin.header.length_units && csv.header.length_units);
  EXPECT_NEAR(*bin.header.length_units, *csv.header.length_units, 1e-9);
  EXPECT_EQ(bin.header.train_number, csv.header.train_number);
  EXPECT_EQ(bin.header.gross_t, 1529.0);
  EXPECT_EQ(bin.header.cars, 50);
  EXPECT_EQ(bin.header.train_number, "3501");
  EXPECT_EQ(bin.header.driver_id, "2118982");  // the file name's driver
  EXPECT_EQ(bin.header.route, text_or(csv.rows.at(0).route_id));
  EXPECT_EQ(bin.header.route, csv.header.route);
  // Header-only keys are facts, not rows, in both forms.
  for (const RecordRow& r : bin.rows) EXPECT_NE(r.event_name, "总重") << "line " << r.line;
  EXPECT_EQ(bin.header.start_date, "2023-06-04");
  ASSERT_FALSE(bin.rows.empty());
  EXPECT_EQ(bin.rows.front().time_ms, csv.rows.front().time_ms);  // 17:29:01
  EXPECT_EQ(bin.rows.front().time_ms, ms(2023, 6, 4, 17, 29, 1));
  EXPECT_EQ(bin.rows.back().time_ms, csv.rows.back().time_ms);

  // Rows within 2 % in number.
  const double nb = static_cast<double>(bin.rows.size()), nc = static_cast<double>(csv.rows.size());
  EXPECT_LE(std::abs(nb - nc) / nc, 0.02) << nb << " binary rows, " << nc << " CSV rows";
  EXPECT_EQ(st.rows, static_cast<std::int64_t>(bin.rows.size()));
  EXPECT_EQ(st.unknown, 0);

  // Row by row: pair each CSV row with the next unpaired binary row of the same
  // second and event; compare the columns on the pairs.
  std::map<std::pair<std::int64_t, std::string>, std::vector<std::size_t>> queue;
  for (std::size_t i = bin.rows.size(); i-- > 0;)
    queue[{bin.rows[i].time_ms, bin.rows[i].event_name}].push_back(i);
  std::size_t paired = 0, equal = 0;
  std::vector<std::string> unpaired, differ;
  for (const RecordRow& c : csv.rows) {
    auto it = queue.find({c.time_ms, c.event_name});
    if (it == queue.end() || it->second.empty()) {
      unpaired.push_back(c.event_name + " line " + std::to_string(c.line));
      continue;
    }
    const RecordRow& b = bin.rows[it->second.back()];
    it->second.pop_back();
    ++paired;
    std::string why;
    auto cmp = [&](const char* name, const std::optional<double>& x,
                   const std::optional<double>& y, bool only_when_csv_has) {
      if (only_when_csv_has && !y) return;
      if (x != y)
        why += std::string(" ") + name + " " + (x ? std::to_string(*x) : "-") + " vs " +
               (y ? std::to_string(*y) : "-");
    };
    cmp("km", b.km_post_m, c.km_post_m, false);
    cmp("speed", b.speed_kmh, c.speed_kmh, false);
    cmp("limit", b.limit_kmh, c.limit_kmh, false);
    cmp("pipe", b.pipe_kpa, c.pipe_kpa, false);
    cmp("cylinder", b.cylinder_kpa, c.cylinder_kpa, false);
    cmp("eq1", b.eq_res_kpa, c.eq_res_kpa, true);
    cmp("eq2", b.eq_res2_kpa, c.eq_res2_kpa, true);
    if (why.empty())
      ++equal;
    else
      differ.push_back("line " + std::to_string(c.line) + " " + c.event_name + ":" + why);
  }
  for (const std::string& u : unpaired) std::cout << "  CSV row without a binary row: " << u << "\n";
  for (const std::string& d : differ) std::cout << "  differs: " << d << "\n";
  std::cout << "  " << paired << " of " << csv.rows.size() << " CSV rows paired, " << equal
            << " equal on time, event, km, speed, limit, pipe, cylinder, eq. reservoirs\n";
  EXPECT_GE(static_cast<double>(paired), 0.98 * nc);
  EXPECT_GE(static_cast<double>(equal), 0.98 * static_cast<double>(paired));
  // What the doc lists (docs/lkj-binary.md §9): the one unpaired row is LKJ结束,
  // which no record of the binary holds.
  ASSERT_EQ(unpaired.size(), 1u);
  EXPECT_EQ(unpaired[0].rfind("LKJ结束", 0), 0u);
  EXPECT_TRUE(differ.empty());
}

TEST(BinaryRecord, TruncatedAndBitFlippedSampleDecodesOrIsRefusedAtAnOffset) {
  REQUIRE_SAMPLE();
  const std::string good = testutil::read_all(kSampleBin);
  int decoded = 0, refused = 0;
  auto check = [&](const std::string& bytes, const std::string& what) {
    std::string why;
    const auto at = refused_at(bytes, &why);
    if (!at) {
      ++decoded;
      return;
    }
    ++refused;
    EXPECT_GE(*at, 0) << what << ": " << why;
    EXPECT_LE(*at, static_cast<std::int64_t>(bytes.size())) << what << ": " << why;
    EXPECT_NE(why.find("byte " + std::to_string(*at)), std::string::npos) << why;
  };
  for (std::size_t cut = 997; cut < good.size(); cut += 997)
    check(good.substr(0, cut), "cut at " + std::to_string(cut));
  const int cuts_refused = refused;
  EXPECT_GT(cuts_refused, 40);  // most cuts fall inside a record
  std::mt19937 rng(17);
  std::uniform_int_distribution<std::size_t> byte(0, good.size() - 1);
  std::uniform_int_distribution<int> bit(0, 7);
  for (int i = 0; i < 1000; ++i) {
    std::string flipped = good;
    const std::size_t at = byte(rng);
    flipped[at] = static_cast<char>(flipped[at] ^ (1 << bit(rng)));
    check(flipped, "flip at " + std::to_string(at));
  }
  std::cout << "  47 cuts + 1000 flips: " << decoded << " decode, " << refused
            << " refused at an offset\n";
  EXPECT_EQ(decoded + refused, 1000 + static_cast<int>(good.size() / 997));
}

TEST(BinaryRecord, RefusedCopiesWriteNothingToTheStore) {
  REQUIRE_SAMPLE();
  const std::string good = testutil::read_all(kSampleBin);
  std::mt19937 rng(18);
  std::uniform_int_distribution<std::size_t> byte(0x110, good.size() - 11);
  int refused = 0, tried = 0;
  while (refused < 20 && tried < 400) {
    ++tried;
    std::string bad = good;
    const std::size_t at = byte(rng);
    bad[at] = static_cast<char>(bad[at] ^ 0x0A);  // 0..9 -> A..F in one nibble or more
    Store s(":memory:");
    auto r = ltd::ingest::ingest_bytes(s, bad, "flipped.0604");
    if (r.status != IngestStatus::kRejected) continue;
    ++refused;
    EXPECT_EQ(r.error.rfind("flipped.0604: byte ", 0), 0u) << r.error;
    EXPECT_FALSE(r.binary.has_value());
    EXPECT_EQ(testutil::count(s.db(), "files"), 0) << r.error;
    EXPECT_EQ(testutil::count(s.db(), "trips"), 0) << r.error;
    EXPECT_EQ(testutil::count(s.db(), "records"), 0) << r.error;
  }
  EXPECT_EQ(refused, 20);
}

TEST(BinaryRecord, IngestStoresTheSampleAndFindsItsCsvAsTheSameTrip) {
  REQUIRE_SAMPLE();
  for (bool binary_first : {true, false}) {
    SCOPED_TRACE(binary_first ? "binary first" : "CSV first");
    Store s(":memory:");
    const fs::path first = binary_first ? kSampleBin : kSampleCsv;
    const fs::path second = binary_first ? kSampleCsv : kSampleBin;
    auto a = ltd::ingest::ingest_file(s, first);
    ASSERT_EQ(a.status, IngestStatus::kIngested) << a.error;
    auto b = ltd::ingest::ingest_file(s, second);
    EXPECT_EQ(b.status, IngestStatus::kDuplicate) << b.error;
    EXPECT_EQ(b.duplicate_of, "trip");
    EXPECT_EQ(b.copy_rule, "same-trip");
    EXPECT_EQ(b.trip_id, a.trip_id);
    EXPECT_EQ(testutil::count(s.db(), "trips"), 1);
    // The second file is kept as a file event, a copy of the trip; no second records.
    EXPECT_EQ(testutil::count(s.db(), "files"), 2);
    EXPECT_EQ(testutil::count(s.db(), "records"), a.rows);
    EXPECT_EQ(testutil::dump(s.db(), "SELECT file_id, trip_id, rule FROM file_copies"),
              "2|" + std::to_string(*a.trip_id) + "|same-trip\n");
    const auto& bin = binary_first ? a : b;
    EXPECT_EQ(bin.format, "lkj-binary");
    ASSERT_TRUE(bin.binary.has_value());
    EXPECT_EQ(bin.binary->unknown, 0);
    if (binary_first) {
      EXPECT_EQ(a.rows, 1905);
      EXPECT_EQ(testutil::dump(s.db(), "SELECT encoding, separator, km_unit FROM files"),
                "lkj-binary||m\nutf-8|,|m\n");
      EXPECT_EQ(testutil::dump(s.db(),
                               "SELECT train_number, driver_id, route, gross_t, payload_t, cars, "
                               "length_units, start_date, row_count FROM trips"),
                "3501|2118982|5|1529.0|392.0|50|62.4|2023-06-04|1905\n");
    }
  }
}

TEST(BinaryRecord, CliMixedDirectoryStoresTwoTripsAndReportsOneDuplicate) {
  REQUIRE_SAMPLE();
  testutil::TempDir dir;
  const fs::path in = dir.path() / "in";
  fs::create_directories(in);
  // The binary under a name that says nothing: detected by its magic.
  fs::copy_file(kSampleBin, in / "download_a.dat");
  fs::copy_file(kSampleCsv, in / "download_b.csv");
  fs::copy_file(kFixtures / "trip_utf8.csv", in / "other_trip.csv");
  const std::string db = dir.file("s.db");
  auto r = testutil::run({LTDSCORE_BIN, "ingest", in.string(), "--db", db, "--json", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["totals"]["ingested"], 2);
  EXPECT_EQ(j["totals"]["duplicate"], 1);
  EXPECT_EQ(j["totals"]["duplicate_trip"], 1);
  EXPECT_EQ(j["totals"]["binary"], 1);
  EXPECT_EQ(j["totals"]["unknown_records"], 0);
  ASSERT_EQ(j["files"].size(), 3u);
  EXPECT_EQ(j["files"][0]["format"], "lkj-binary");
  EXPECT_EQ(j["files"][0]["status"], "ingested");
  EXPECT_GT(j["files"][0]["binary"]["silent"].get<int>(), 0);
  EXPECT_EQ(j["files"][1]["status"], "duplicate");
  EXPECT_EQ(j["files"][1]["duplicate_of"], "trip");
  EXPECT_EQ(j["files"][1]["trip_id"], j["files"][0]["trip_id"]);
  EXPECT_EQ(j["files"][2]["status"], "ingested");
  {
    Store s(db);
    EXPECT_EQ(testutil::count(s.db(), "trips"), 2);
  }
  // A second run changes nothing: every file is a byte duplicate now (the CSV was
  // kept as a copy of the binary's trip).
  const std::string before = testutil::store_bytes_hash(db);
  auto t = testutil::run({LTDSCORE_BIN, "ingest", in.string(), "--db", db, "-q"});
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("0 ingested, 3 duplicate (0 same trip)"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("download_b.csv\ttrip 1\t1905 rows\tduplicate of trip 1 (same bytes)"),
            std::string::npos)
      << t.out;
  EXPECT_EQ(testutil::store_bytes_hash(db), before);
  // The text report of a fresh store.
  auto u = testutil::run({LTDSCORE_BIN, "ingest", in.string(), "--db", dir.file("t.db"), "-q"});
  ASSERT_EQ(u.exit_code, 0) << u.err;
  EXPECT_NE(u.out.find("2 ingested, 1 duplicate (1 same trip)"), std::string::npos) << u.out;
  EXPECT_NE(u.out.find("download_b.csv\ttrip 1\t1905 rows\tduplicate of trip 1 (same trip)"),
            std::string::npos)
      << u.out;
  EXPECT_NE(u.out.find("binary: 2956 records"), std::string::npos) << u.out;
}
