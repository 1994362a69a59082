// Trip identity by content (docs/store.md "Trip identity"): the same trip in
// another encoding, with other line endings, a BOM, a trailing newline or in
// another format is one trip; every copy is kept as a file and reported as a
// duplicate of the first. The hash written at ingest is the one computed from
// the stored rows (migration 0010's backfill), and stores made before 0010 get
// their hashes, with earlier duplicates listed.
#include <gtest/gtest.h>

#include <algorithm>

#include <string>
#include <vector>

#include "ingest/encoding.h"
#include "service/ingest/ingest_files.h"
#include "service/store/store.h"
#include "service/store/trip_identity.h"
#include <nlohmann/json.hpp>

#include "store_test_util.h"
#include "tests/store/store_proc_util.h"

namespace ltd {
namespace {

namespace fs = std::filesystem;
using ingest::IngestStatus;
using store::Store;

const fs::path kFixtures = fs::path(LTD_SOURCE_DIR) / "tests/fixtures/lkj";
const fs::path kShared = fs::path(LTD_SOURCE_DIR) / "../shared/data/real-lkj";

std::string replace_all(std::string s, const std::string& a, const std::string& b) {
  for (std::size_t p = 0; (p = s.find(a, p)) != std::string::npos; p += b.size())
    s.replace(p, a.size(), b);
  return s;
}

std::string stored_hash(Store& s, std::int64_t trip) {
  return testutil::dump(s.db(), "SELECT sha256 FROM trip_contents WHERE trip_id = " +
                                    std::to_string(trip));
}

struct Copy {
  std::string name, bytes;
};

// One export re-encoded every way a depot's tools do it.
std::vector<Copy> reencoded_copies() {
  const std::string utf8 = testutil::read_all(kFixtures / "trip_utf8.csv");
  std::vector<Copy> c;
  c.push_back({"crlf.csv", replace_all(utf8, "\n", "\r\n")});
  c.push_back({"bom.csv", "\xEF\xBB\xBF" + utf8});
  c.push_back({"trailing_newline.csv", utf8 + "\n"});
  c.push_back({"no_final_newline.csv", utf8.substr(0, utf8.size() - 1)});
  c.push_back({"bom_crlf.csv", "\xEF\xBB\xBF" + replace_all(utf8, "\n", "\r\n")});
  // The fixture variants: GBK + tab, BOM + CRLF + key=value block + km, split 工况.
  for (const char* f : {"trip_gbk.txt", "trip_utf8_bom_block.csv", "trip_split_handle.csv"})
    c.push_back({f, testutil::read_all(kFixtures / f)});
  return c;
}

TEST(TripIdentity, ReencodedCopiesAreOneTripAndReportedAsDuplicates) {
  Store s(":memory:");
  auto first = ingest::ingest_file(s, kFixtures / "trip_utf8.csv");
  ASSERT_EQ(first.status, IngestStatus::kIngested) << first.error;
  const auto copies = reencoded_copies();
  for (const Copy& c : copies) {
    SCOPED_TRACE(c.name);
    auto r = ingest::ingest_bytes(s, c.bytes, c.name);
    EXPECT_EQ(r.status, IngestStatus::kDuplicate) << r.error;
    EXPECT_EQ(r.duplicate_of, "trip");
    EXPECT_EQ(r.copy_rule, "content");
    EXPECT_EQ(r.trip_id, first.trip_id);
    EXPECT_EQ(r.rows, 55);
  }
  // One trip; every copy is a file event pointing at it.
  EXPECT_EQ(testutil::count(s.db(), "trips"), 1);
  EXPECT_EQ(testutil::count(s.db(), "records"), 55);
  EXPECT_EQ(testutil::count(s.db(), "files"), 1 + static_cast<std::int64_t>(copies.size()));
  EXPECT_EQ(testutil::dump(s.db(), "SELECT count(*), min(trip_id), max(trip_id), min(rule), "
                                   "max(rule) FROM file_copies"),
            std::to_string(copies.size()) + "|1|1|content|content\n");
  EXPECT_EQ(testutil::dump(s.db(), "SELECT count(DISTINCT sha256) FROM files"),
            std::to_string(copies.size() + 1) + "\n");
  EXPECT_EQ(testutil::dump(s.db(), "SELECT encoding FROM files ORDER BY id"),
            "utf-8\nutf-8\nutf-8-bom\nutf-8\nutf-8\nutf-8-bom\ngb18030\nutf-8-bom\nutf-8\n");
  EXPECT_EQ(testutil::dump(s.db(), "PRAGMA foreign_key_check"), "");
}

TEST(TripIdentity, CopyAgainIsAByteDuplicateAndChangesNothing) {
  testutil::TempDir dir;
  const std::string db = dir.file("s.db");
  const std::string crlf =
      replace_all(testutil::read_all(kFixtures / "trip_utf8.csv"), "\n", "\r\n");
  {
    Store s(db);
    ASSERT_EQ(ingest::ingest_file(s, kFixtures / "trip_utf8.csv").status, IngestStatus::kIngested);
    ASSERT_EQ(ingest::ingest_bytes(s, crlf, "crlf.csv").status, IngestStatus::kDuplicate);
  }
  const std::string before = testutil::store_bytes_hash(db);
  {
    Store s(db);
    auto r = ingest::ingest_bytes(s, crlf, "crlf_again.csv");
    EXPECT_EQ(r.status, IngestStatus::kDuplicate);
    EXPECT_EQ(r.duplicate_of, "file");
    EXPECT_EQ(r.trip_id, 1);
    EXPECT_EQ(r.rows, 55);
  }
  EXPECT_EQ(testutil::store_bytes_hash(db), before);
  // Through the binary: the text and the JSON report name the trip.
  testutil::write_all(dir.path() / "lf.csv", testutil::read_all(kFixtures / "trip_utf8.csv") + "\n");
  auto t = testutil::run({LTDSCORE_BIN, "ingest", (dir.path() / "lf.csv").string(), "--db", db});
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("lf.csv\ttrip 1\t55 rows\tduplicate of trip 1 (same content)"),
            std::string::npos)
      << t.out;
  EXPECT_NE(t.out.find("0 ingested, 1 duplicate (1 same trip)"), std::string::npos) << t.out;
  auto j = testutil::run(
      {LTDSCORE_BIN, "ingest", (dir.path() / "lf.csv").string(), "--db", db, "--json"});
  ASSERT_EQ(j.exit_code, 0) << j.err;
  const auto rep = nlohmann::json::parse(j.out);
  EXPECT_EQ(rep["files"][0]["duplicate_of"], "file");
  EXPECT_EQ(rep["files"][0]["duplicate_of_trip"], 1);
  EXPECT_EQ(rep["files"][0]["duplicate_rule"], "bytes");
}

TEST(TripIdentity, XlsTextAndGbkOfOneLayoutAreOneTrip) {
  for (const char* layout : {"layout_utf8_interleaved", "layout_vendor_split"}) {
    SCOPED_TRACE(layout);
    Store s(":memory:");
    const std::string base = layout;
    auto a = ingest::ingest_file(s, kFixtures / (base + ".csv"));
    ASSERT_EQ(a.status, IngestStatus::kIngested) << a.error;
    for (const std::string& other : {base + ".xls", base + "_gbk.txt"}) {
      auto r = ingest::ingest_file(s, kFixtures / other);
      EXPECT_EQ(r.status, IngestStatus::kDuplicate) << other << ": " << r.error;
      EXPECT_EQ(r.copy_rule, "content") << other;
      EXPECT_EQ(r.trip_id, a.trip_id) << other;
    }
    EXPECT_EQ(testutil::count(s.db(), "trips"), 1);
    EXPECT_EQ(testutil::count(s.db(), "files"), 3);
  }
}

TEST(TripIdentity, OtherContentIsAnotherTrip) {
  // The canonical form covers the header facts and every record value: a changed
  // driver, one changed pressure, one row less are other trips.
  const std::string utf8 = testutil::read_all(kFixtures / "trip_utf8.csv");
  Store s(":memory:");
  ASSERT_EQ(ingest::ingest_bytes(s, utf8, "a.csv").status, IngestStatus::kIngested);
  const std::string drv = ",,司机号,,,,,,,,,,,,,,,,2034";
  ASSERT_NE(utf8.find(drv), std::string::npos);
  std::vector<Copy> others = {
      {"driver.csv", replace_all(utf8, drv, ",,司机号,,,,,,,,,,,,,,,,2035")},
      {"one_row_less.csv", utf8.substr(0, utf8.rfind('\n', utf8.size() - 2) + 1)},
  };
  // One pressure of one record: the last row's 管压 field.
  {
    std::string t = utf8;
    const std::size_t row = t.rfind('\n', t.size() - 2) + 1;
    std::size_t p = row;
    for (int i = 0; i < 13; ++i) p = t.find(',', p) + 1;
    const std::size_t e = t.find(',', p);
    const std::string old = t.substr(p, e - p);
    ASSERT_FALSE(old.empty());
    t.replace(p, e - p, old == "600" ? "599" : "600");
    others.push_back({"pressure.csv", t});
  }
  for (const Copy& c : others) {
    auto r = ingest::ingest_bytes(s, c.bytes, c.name);
    EXPECT_EQ(r.status, IngestStatus::kIngested) << c.name << ": " << r.error;
  }
  EXPECT_EQ(testutil::count(s.db(), "trips"), 4);
  EXPECT_EQ(testutil::dump(s.db(), "SELECT count(DISTINCT sha256) FROM trip_contents"), "4\n");
  EXPECT_EQ(testutil::count(s.db(), "file_copies"), 0);
}

TEST(TripIdentity, HashAtIngestIsTheHashOfTheStoredRows) {
  // The ingest hashes what it binds while streaming; migration 0010 hashes what
  // is stored. Both must agree for every input form, or an old store's trips
  // would not be recognised.
  std::vector<fs::path> files;
  for (const char* f : {"trip_utf8.csv", "trip_utf8_bom_block.csv", "trip_gbk.txt",
                        "trip_split_handle.csv", "layout_utf8_interleaved.xls",
                        "layout_vendor_split_gbk.txt"})
    files.push_back(kFixtures / f);
  const fs::path bin = kShared / "1906_23501_2118982_001.0604";
  if (fs::exists(bin)) files.push_back(bin);  // the binary decoder's rows too
  for (const fs::path& p : files) {
    SCOPED_TRACE(p.filename().string());
    Store s(":memory:");
    auto r = ingest::ingest_file(s, p);
    ASSERT_EQ(r.status, IngestStatus::kIngested) << r.error;
    EXPECT_EQ(stored_hash(s, *r.trip_id),
              store::stored_trip_content_sha256(s.db().handle(), *r.trip_id) + "\n");
    EXPECT_EQ(testutil::dump(s.db(), "SELECT ltd_trip_content_sha256(1) = sha256 FROM "
                                     "trip_contents WHERE trip_id = 1"),
              "1\n");
    // store_parsed (parse_lkj's rows) writes the same hash.
    if (p.extension() != ".0604") {
      Store b(":memory:");
      const std::string bytes = testutil::read_all(p);
      ingest::ParseOptions po;
      po.file_name = p.filename().string();
      auto rb = ingest::store_parsed(b, ingest::parse_lkj(bytes, po), po.file_name, r.sha256,
                                     static_cast<std::int64_t>(bytes.size()));
      ASSERT_EQ(rb.status, IngestStatus::kIngested);
      EXPECT_EQ(stored_hash(b, *rb.trip_id), stored_hash(s, *r.trip_id));
    }
  }
}

TEST(TripIdentity, StoreFromBeforeMigration0010GetsHashesAndListsEarlierDuplicates) {
  testutil::TempDir dir;
  const std::string db = dir.file("old.db");
  {
    Store s(db);
    ASSERT_EQ(ingest::ingest_file(s, kFixtures / "trip_utf8.csv").status, IngestStatus::kIngested);
    ASSERT_EQ(ingest::ingest_file(s, kFixtures / "layout_vendor_split.csv").status,
              IngestStatus::kIngested);
  }
  {
    // Back to the schema before 0010: its objects removed; then the same trip stored a second
    // time, as identity by bytes used to do for a GBK copy.
    store::Connection c(db);
    c.exec("DROP VIEW duplicate_trips; DROP TABLE file_copies; DROP TABLE trip_contents;");
    const auto& m = store::migrations();
    const auto m10 = std::find_if(m.begin(), m.end(), [](const store::Migration& x) {
      return x.path == "schema/0010_trip_identity.sql";
    });
    ASSERT_NE(m10, m.end());
    // Migrations after 0010 are undone too, so that reopening applies 0010 and them again.
    for (auto later = m10 + 1; later != m.end(); ++later) {
      if (later->path.find("_gear_capacity") != std::string::npos) {
        c.exec("ALTER TABLE scene_results DROP COLUMN gear_solid_connections;"
               "ALTER TABLE scene_results DROP COLUMN gear_over_limit_connections;"
               "ALTER TABLE scores DROP COLUMN safety_failed;");
      } else {
        FAIL() << "undo migration " << later->path << " here";
      }
    }
    c.exec("PRAGMA user_version=" + std::to_string(m10->version - 1));
    c.exec("PRAGMA foreign_keys=OFF");
    c.exec(
        "INSERT INTO files (id, sha256, name, size, encoding, separator, km_unit, ingested_at, "
        "columns) SELECT 3, printf('%064d', 3), 'copy.txt', size, 'gb18030', char(9), km_unit, "
        "ingested_at, columns FROM files WHERE id = 1;"
        "INSERT INTO trips SELECT 3, 3, train_number, driver_id, driver_name, co_driver_id, "
        "loco_type, loco_number, route, service_kind, loco_role, device, depot, start_station, "
        "end_station, start_date, gross_t, cars, length_units, payload_t, loaded_cars, "
        "empty_cars, passenger_cars, pipe_standard_kpa, formation, start_ms, end_ms, row_count, "
        "facts FROM trips WHERE id = 1;"
        "INSERT INTO records SELECT 3, seq, line + 1, source_seq, time_ms, event_name, "
        "event_code, route_id, km_post_m, distance_m, signal_id, signal_type, cab_signal, "
        "speed_kmh, limit_kmh, handle_state, neutral, direction, mode, handle_level, pipe_kpa, "
        "cylinder_kpa, eq_res_kpa, eq_res2_kpa, rpm_current, other, extra FROM records "
        "WHERE trip_id = 1;");
  }
  Store s(db);  // migration 0010
  EXPECT_EQ(s.schema_version(), store::known_schema_version());
  EXPECT_EQ(testutil::dump(s.db(), "SELECT trip_id FROM trip_contents ORDER BY trip_id"),
            "1\n2\n3\n");
  EXPECT_EQ(stored_hash(s, 3), stored_hash(s, 1));
  EXPECT_NE(stored_hash(s, 2), stored_hash(s, 1));
  EXPECT_EQ(testutil::dump(s.db(), "SELECT trip_id, duplicate_of FROM duplicate_trips"), "3|1\n");
  // A new copy of that content is a duplicate of the first trip, not of its repeat.
  auto r = ingest::ingest_file(s, kFixtures / "trip_gbk.txt");
  EXPECT_EQ(r.status, IngestStatus::kDuplicate);
  EXPECT_EQ(r.trip_id, 1);
  EXPECT_EQ(testutil::dump(s.db(), "PRAGMA integrity_check"), "ok\n");
}

TEST(TripIdentity, ContentTablesAreAppendOnly) {
  Store s(":memory:");
  ASSERT_EQ(ingest::ingest_file(s, kFixtures / "trip_utf8.csv").status, IngestStatus::kIngested);
  ASSERT_EQ(ingest::ingest_file(s, kFixtures / "trip_gbk.txt").status, IngestStatus::kDuplicate);
  for (const char* sql : {"UPDATE trip_contents SET sha256 = printf('%064d', 0)",
                          "DELETE FROM trip_contents", "UPDATE file_copies SET trip_id = 1",
                          "DELETE FROM file_copies"}) {
    SCOPED_TRACE(sql);
    try {
      s.db().exec(sql);
      ADD_FAILURE() << "accepted";
    } catch (const store::SqliteError& e) {
      EXPECT_NE(std::string(e.what()).find("append-only"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace ltd
