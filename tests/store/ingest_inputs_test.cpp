// What ingest_file reads: regular files only (a FIFO blocked for ever, /dev/zero
// ended in bad_alloc), up to a size cap; every column of the file is kept, also
// an unknown one whose name repeats.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <future>

#include "service/ingest/ingest_files.h"
#include "service/store/store.h"
#include "store_test_util.h"
#include "tests/store/store_proc_util.h"

namespace ltd {
namespace {

namespace fs = std::filesystem;
using ingest::IngestStatus;

TEST(IngestInputs, FifoIsRefusedAtOnceNotWaitedOn) {
  testutil::TempDir dir;
  const std::string fifo = dir.file("pipe.csv");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  store::Store s(":memory:");
  // No writer ever opens the FIFO: before, open(2) waited for one for ever.
  auto f = std::async(std::launch::async, [&] { return ingest::ingest_file(s, fifo); });
  ASSERT_EQ(f.wait_for(std::chrono::seconds(5)), std::future_status::ready)
      << "ingest blocked on a FIFO";
  const auto r = f.get();
  EXPECT_EQ(r.status, IngestStatus::kRejected);
  EXPECT_EQ(r.error, fifo + ": cannot read: not a regular file (a FIFO); only regular files are ingested");
  EXPECT_EQ(testutil::count(s.db(), "files"), 0);
}

TEST(IngestInputs, DevZeroIsRefusedAsADevice) {
  store::Store s(":memory:");
  const auto r = ingest::ingest_file(s, "/dev/zero");
  EXPECT_EQ(r.status, IngestStatus::kRejected);
  EXPECT_NE(r.error.find("/dev/zero: cannot read: not a regular file (a character device)"),
            std::string::npos)
      << r.error;
  // And through the CLI: exit 1 with the message, not a bad_alloc (exit 3).
  testutil::TempDir dir;
  auto run = testutil::run({LTDSCORE_BIN, "ingest", "/dev/zero", "--db", dir.file("s.db")});
  EXPECT_EQ(run.exit_code, 1) << run.err;
  EXPECT_NE(run.err.find("not a regular file"), std::string::npos) << run.err;
}

TEST(IngestInputs, FileOverTheSizeCapIsRejectedUnread) {
  testutil::TempDir dir;
  const fs::path p = fs::path(LTD_SOURCE_DIR) / "tests/fixtures/lkj/trip_utf8.csv";
  const auto size = fs::file_size(p);
  store::Store s(":memory:");
  ingest::IngestOptions o;
  o.max_file_bytes = size - 1;
  auto r = ingest::ingest_file(s, p, o);
  EXPECT_EQ(r.status, IngestStatus::kRejected);
  EXPECT_NE(r.error.find("file is " + std::to_string(size) + " bytes, more than the limit of " +
                         std::to_string(size - 1) + " bytes"),
            std::string::npos)
      << r.error;
  EXPECT_EQ(testutil::count(s.db(), "files"), 0);
  o.max_file_bytes = size;  // at the cap: read
  EXPECT_EQ(ingest::ingest_file(s, p, o).status, IngestStatus::kIngested);
  // The CLI option, in MiB.
  std::string big(3u << 20, 'x');
  testutil::write_all(dir.path() / "big.csv", big);
  auto run = testutil::run({LTDSCORE_BIN, "ingest", dir.file("big.csv"), "--db",
                            dir.file("s.db"), "--max-file-mb", "2"});
  EXPECT_EQ(run.exit_code, 1) << run.err;
  EXPECT_NE(run.err.find("more than the limit of 2097152 bytes (ingest --max-file-mb)"),
            std::string::npos)
      << run.err;
}

TEST(IngestInputs, RepeatedUnknownColumnNamesKeepEveryColumn) {
  // Two columns called 备注 (neither known): the second was dropped from extra.
  store::Store s(":memory:");
  auto r = ingest::ingest_bytes(s,
                                "时间,事件,速度,备注,备注,备注\n"
                                "08:00:00,开车,0,first,second,third\n"
                                "08:00:01,a,1,x,,z\n",
                                "repeated.csv");
  ASSERT_EQ(r.status, IngestStatus::kIngested) << r.error;
  EXPECT_EQ(testutil::dump(s.db(), "SELECT extra FROM records ORDER BY seq"),
            "{\"备注\":\"first\",\"备注#2\":\"second\",\"备注#3\":\"third\"}\n"
            "{\"备注\":\"x\",\"备注#2\":\"\",\"备注#3\":\"z\"}\n");
}

}  // namespace
}  // namespace ltd
