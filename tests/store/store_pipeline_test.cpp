// End to end through parse_lkj: the four fixture variants store identical
// content; duplicates; bad inputs rejected with file:line:column leaving the
// store byte-for-byte unchanged; directory walking.
#include <gtest/gtest.h>

#include <random>
#include <regex>
#include <set>

#include "service/ingest/ingest_files.h"
#include "service/ingest/input_walk.h"
#include "service/store/store.h"
#include "store_test_util.h"
#include "tests/store/store_proc_util.h"

namespace ltd {
namespace {

namespace fs = std::filesystem;
using ingest::IngestStatus;
using store::Store;

const fs::path kFixtures = fs::path(LTD_SOURCE_DIR) / "tests/fixtures/lkj";
const char* kVariants[] = {"trip_utf8.csv", "trip_utf8_bom_block.csv", "trip_gbk.txt",
                           "trip_split_handle.csv"};

using testutil::trip_content;

TEST(StorePipeline, FixtureVariantsStoreIdenticalContent) {
  // Each variant in a store of its own stores the same trip content.
  std::vector<std::string> contents;
  std::set<std::string> encodings;
  for (const char* v : kVariants) {
    Store s(":memory:");
    auto r = ingest::ingest_file(s, kFixtures / v);
    ASSERT_EQ(r.status, IngestStatus::kIngested) << v << ": " << r.error;
    EXPECT_EQ(r.rows, 55) << v;
    contents.push_back(trip_content(s.db(), *r.trip_id));
    encodings.insert(testutil::dump(s.db(), "SELECT encoding || separator FROM files WHERE id = " +
                                                std::to_string(*r.file_id)));
    EXPECT_EQ(testutil::dump(s.db(),
                             "SELECT count(*) FROM trips WHERE driver_id = '2034' AND "
                             "gross_t = 20160 AND cars = 210 AND pipe_standard_kpa = 600"),
              "1\n")
        << v;
  }
  EXPECT_EQ(encodings.size(), 3u);  // utf-8 ',', utf-8-bom ',', gb18030 tab
  ASSERT_GT(contents[0].size(), 1000u);
  for (std::size_t i = 1; i < contents.size(); ++i)
    EXPECT_EQ(contents[i], contents[0]) << kVariants[i] << " differs from " << kVariants[0];
  // In one store they are one trip: the other three are copies of the first.
  Store s(":memory:");
  for (const char* v : kVariants) {
    auto r = ingest::ingest_file(s, kFixtures / v);
    EXPECT_EQ(r.status, v == kVariants[0] ? IngestStatus::kIngested : IngestStatus::kDuplicate)
        << v << ": " << r.error;
    EXPECT_EQ(r.trip_id, 1) << v;
  }
  EXPECT_EQ(testutil::count(s.db(), "records"), 55);
  EXPECT_EQ(testutil::count(s.db(), "files"), 4);
  EXPECT_EQ(testutil::count(s.db(), "file_copies"), 3);
}

TEST(StorePipeline, StreamedIngestStoresWhatParseLkjParses) {
  // ingest_bytes streams rows from the parser into the store; store_parsed takes
  // parse_lkj's RecordRows: both must store the same content (quoted cells, extra
  // columns, both encodings, split 工况 included).
  for (const char* v : kVariants) {
    SCOPED_TRACE(v);
    const std::string bytes = testutil::read_all(kFixtures / v);
    Store a(":memory:"), b(":memory:");
    auto ra = ingest::ingest_bytes(a, bytes, v);
    ASSERT_EQ(ra.status, IngestStatus::kIngested) << ra.error;
    ingest::ParseOptions po;
    po.file_name = v;
    auto rb = ingest::store_parsed(b, ingest::parse_lkj(bytes, po), v, ra.sha256,
                                   static_cast<std::int64_t>(bytes.size()));
    EXPECT_EQ(ra.rows, rb.rows);
    EXPECT_EQ(trip_content(a.db(), *ra.trip_id), trip_content(b.db(), *rb.trip_id));
    EXPECT_EQ(testutil::dump(a.db(), "SELECT name, size, encoding, separator, km_unit, columns "
                                     "FROM files"),
              testutil::dump(b.db(), "SELECT name, size, encoding, separator, km_unit, columns "
                                     "FROM files"));
    EXPECT_EQ(testutil::dump(a.db(), "PRAGMA foreign_keys"), "1\n");  // restored
    EXPECT_EQ(testutil::dump(a.db(), "PRAGMA foreign_key_check"), "");
  }
}

TEST(StorePipeline, KmUnitDecidedByLaterRowsIsAppliedToEveryRow) {
  // §7: km when any value has a decimal point and all are below 10 000. The first
  // km value alone can mislead the streaming ingest either way; the stored values
  // must be those of the whole-file decision.
  const std::string head = "时间,事件,速度,公里标\n";
  struct Case {
    std::string rows, unit, stored;
  } cases[] = {
      {"08:00:00,a,0,12\n08:00:01,a,0,12.5\n", "km", "12000.0\n12500.0\n"},
      {"08:00:00,a,0,12.5\n08:00:01,a,0,12000.5\n", "m", "12.5\n12000.5\n"},
      {"08:00:00,a,0,353.2\n08:00:01,a,0,353.25\n", "km", "353200.0\n353250.0\n"},
      {"08:00:00,a,0,\n08:00:01,a,0,353200\n", "m", "∅\n353200.0\n"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.rows);
    Store s(":memory:");
    auto r = ingest::ingest_bytes(s, head + c.rows, "k.csv");
    ASSERT_EQ(r.status, IngestStatus::kIngested) << r.error;
    EXPECT_EQ(testutil::dump(s.db(), "SELECT km_unit FROM files"), c.unit + "\n");
    EXPECT_EQ(testutil::dump(s.db(), "SELECT km_post_m FROM records ORDER BY seq"), c.stored);
    EXPECT_EQ(testutil::count(s.db(), "files"), 1);
    EXPECT_EQ(testutil::count(s.db(), "trips"), 1);
  }
}

TEST(StorePipeline, RejectionRestoresForeignKeysAndWritesNothing) {
  Store s(":memory:");
  // Row 3 parses (-20 kPa is within the parser's -50..1200) but the store refuses
  // it (0..1500): rejected at its line and column, nothing written.
  auto r = ingest::ingest_bytes(
      s, "时间,事件,速度,管压\n08:00:00,开车,0,600\n08:00:01,a,0,-20\n", "neg.csv");
  ASSERT_EQ(r.status, IngestStatus::kRejected);
  EXPECT_EQ(r.error.rfind("neg.csv:3:4: 管压: store refused row: ", 0), 0u) << r.error;
  EXPECT_EQ(testutil::count(s.db(), "files"), 0);
  EXPECT_EQ(testutil::count(s.db(), "trips"), 0);
  EXPECT_EQ(testutil::count(s.db(), "records"), 0);
  EXPECT_EQ(testutil::dump(s.db(), "PRAGMA foreign_keys"), "1\n");
}

TEST(StorePipeline, ReingestIsDuplicateAndChangesNothing) {
  testutil::TempDir dir;
  const std::string db = dir.file("s.db");
  std::int64_t trip = 0;
  {
    Store s(db);
    auto r = ingest::ingest_file(s, kFixtures / "trip_utf8.csv");
    ASSERT_EQ(r.status, IngestStatus::kIngested) << r.error;
    trip = *r.trip_id;
  }
  const std::string before = testutil::store_bytes_hash(db);
  {
    Store s(db);
    // Same bytes under another name: still a duplicate (content addressed).
    fs::copy_file(kFixtures / "trip_utf8.csv", dir.path() / "renamed.csv");
    for (const fs::path& p : {kFixtures / "trip_utf8.csv", dir.path() / "renamed.csv"}) {
      auto r = ingest::ingest_file(s, p);
      EXPECT_EQ(r.status, IngestStatus::kDuplicate);
      EXPECT_EQ(r.trip_id, trip);
      EXPECT_EQ(r.rows, 55);
    }
  }
  EXPECT_EQ(testutil::store_bytes_hash(db), before);
}

struct BadCase {
  std::string name;
  std::string bytes;
};

std::vector<BadCase> bad_cases() {
  const std::string good = testutil::read_all(kFixtures / "trip_utf8.csv");
  std::vector<std::string> lines;
  std::size_t pos = 0;
  while (pos < good.size()) {
    std::size_t nl = good.find('\n', pos);
    lines.push_back(good.substr(pos, nl - pos));
    pos = nl + 1;
  }
  auto join = [](const std::vector<std::string>& l) {
    std::string s;
    for (const auto& x : l) s += x + "\n";
    return s;
  };
  auto field = [](std::string line, int idx, const std::string& v) {
    std::size_t a = 0;
    for (int i = 0; i < idx; ++i) a = line.find(',', a) + 1;
    std::size_t b = line.find(',', a);
    return line.replace(a, b - a, v);
  };
  std::vector<BadCase> c;
  // Truncated inside the last row (after a separator: fewer fields).
  std::string trunc = good.substr(0, good.rfind(',', good.size() - 20) + 1);
  c.push_back({"truncated.csv", trunc});
  // Truncated inside a UTF-8 character.
  c.push_back({"truncated_mid_char.csv", good.substr(0, good.size() - 30)});
  auto l = lines;
  l[40] += ",surplus";
  c.push_back({"wrong_column_count.csv", join(l)});
  l = lines;
  l[40] = field(l[40], 13, "6OO");
  c.push_back({"non_numeric_pressure.csv", join(l)});
  l = lines;
  l[40] = field(l[40], 1, "2016-12-11 08:05:00");
  c.push_back({"time_backwards.csv", join(l)});
  std::string garbage;
  std::mt19937 rng(7);
  for (int i = 0; i < 8192; ++i) garbage.push_back(static_cast<char>(rng() & 0xff));
  c.push_back({"garbage.bin", garbage});
  l = lines;
  l[40] += std::string(10 * 1024 * 1024, 'x');
  c.push_back({"ten_mb_line.csv", join(l)});
  return c;
}

TEST(StorePipeline, BadInputIsRejectedWithPositionAndStoreIsByteForByteUnchanged) {
  testutil::TempDir dir;
  const std::string db = dir.file("s.db");
  {
    Store s(db);
    ASSERT_EQ(ingest::ingest_file(s, kFixtures / "trip_gbk.txt").status, IngestStatus::kIngested);
  }
  std::string dump_before;
  {
    store::Connection c(db);
    dump_before = testutil::dump(c, "SELECT * FROM files") +
                  testutil::dump(c, "SELECT * FROM trips") +
                  testutil::dump(c, "SELECT * FROM records");
  }
  const std::string bytes_before = testutil::store_bytes_hash(db);
  ASSERT_FALSE(fs::exists(db + "-wal")) << "last close should checkpoint and remove the WAL";
  for (const BadCase& bc : bad_cases()) {
    SCOPED_TRACE(bc.name);
    const fs::path p = dir.path() / bc.name;
    testutil::write_all(p, bc.bytes);
    // Through the real binary, as a depot would run it.
    auto run = testutil::run({LTDSCORE_BIN, "ingest", p.string(), "--db", db});
    EXPECT_EQ(run.exit_code, 1) << run.err;
    const std::regex where(
        "(^|\n)" + std::regex_replace(p.string(), std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") +
        ":[0-9]+:[0-9]+: [^\n]+");
    EXPECT_TRUE(std::regex_search(run.err, where)) << run.err;
    EXPECT_EQ(testutil::store_bytes_hash(db), bytes_before);
    // And through the library, with the connection kept open.
    Store s(db);
    auto r = ingest::ingest_file(s, p);
    EXPECT_EQ(r.status, IngestStatus::kRejected);
    EXPECT_EQ(r.error.rfind(p.string() + ":", 0), 0u) << r.error;
    s.db().exec("PRAGMA wal_checkpoint(TRUNCATE)");
    EXPECT_EQ(testutil::dump(s.db(), "SELECT * FROM files") +
                  testutil::dump(s.db(), "SELECT * FROM trips") +
                  testutil::dump(s.db(), "SELECT * FROM records"),
              dump_before);
  }
  EXPECT_EQ(testutil::store_bytes_hash(db), bytes_before);
}

TEST(StorePipeline, DirectoriesAreWalkedSortedSkippingHidden) {
  testutil::TempDir dir;
  fs::create_directories(dir.path() / "in/b_sub");
  fs::create_directories(dir.path() / "in/.hidden_dir");
  fs::copy_file(kFixtures / "trip_utf8.csv", dir.path() / "in/c.csv");
  fs::copy_file(kFixtures / "trip_gbk.txt", dir.path() / "in/b_sub/a.txt");
  fs::copy_file(kFixtures / "trip_utf8.csv", dir.path() / "in/a.csv");
  fs::copy_file(kFixtures / "trip_gbk.txt", dir.path() / "in/.hidden.csv");
  fs::copy_file(kFixtures / "trip_gbk.txt", dir.path() / "in/.hidden_dir/x.csv");
  auto files = ingest::expand_inputs({(dir.path() / "in").string(), "/nonexistent/x.csv"});
  ASSERT_EQ(files.size(), 4u);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < 3; ++i) names.push_back(fs::relative(files[i], dir.path()).string());
  EXPECT_EQ(names, (std::vector<std::string>{"in/a.csv", "in/b_sub/a.txt", "in/c.csv"}));
  EXPECT_EQ(files[3], fs::path("/nonexistent/x.csv"));  // kept: reported rejected
  Store s(":memory:");
  auto missing = ingest::ingest_file(s, "/nonexistent/x.csv");
  EXPECT_EQ(missing.status, IngestStatus::kRejected);
  EXPECT_NE(missing.error.find("/nonexistent/x.csv: cannot read"), std::string::npos);
}

}  // namespace
}  // namespace ltd
