// The public real export (../shared/data/real-lkj/ beside the repository): its header
// facts come after LKJ开始, 定量记录 and version rows, and must all be found.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "ingest/lkj_parser.h"

namespace ltd::ingest {
namespace {

const std::filesystem::path kRealDir =
    std::filesystem::path(LTD_SOURCE_DIR) / ".." / "shared" / "data" / "real-lkj";
const std::string kRealCsv = "1906_23501_2118982_001.csv";

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ParserReal, SharedUtf8ExportHeaderFacts) {
  const auto path = kRealDir / kRealCsv;
  if (!std::filesystem::exists(path))
    GTEST_SKIP() << "no real export at " << path << " (checkout outside the workspace)";
  ParseOptions o;
  o.file_name = path.string();
  const ParsedFile f = parse_lkj(read_all(path), o);
  const analysis::TripHeader& h = f.header;
  EXPECT_EQ(h.train_number, "3501");
  EXPECT_EQ(h.service_kind, "freight");
  EXPECT_EQ(h.loco_role, "main");
  EXPECT_EQ(h.gross_t, 1529.0);
  EXPECT_EQ(h.cars, 50);
  EXPECT_EQ(h.payload_t, 392.0);
  EXPECT_EQ(h.length_units, 62.4);  // written 62.400000000000006
  EXPECT_EQ(h.route, "5");          // no 交路号 fact: the rows' 交路id
  // No 司机号 row: the driver from the file name, the on-board record's stem kept by the
  // export (…_2118982_001.csv); the binary's header block gives the same driver.
  EXPECT_EQ(h.driver_id, "2118982");
  EXPECT_EQ(h.start_date, "2023-06-04");
  // Facts verbatim, in file order: the five header rows, then 检测列车管定压 is an event
  // (the train moves at 18:36:04, before it).
  ASSERT_GE(h.facts.size(), 5u);
  EXPECT_EQ(h.facts[0], (std::pair<std::string, std::string>{"客货/本补", "货本,车次：3501"}));
  EXPECT_EQ(h.facts[4], (std::pair<std::string, std::string>{"计长", "62.400000000000006"}));
  EXPECT_EQ(h.facts.size(), 5u);
  // 1,911 table rows (the file has 1,912 lines with the column header) minus 5 facts.
  EXPECT_EQ(f.rows.size(), 1911u - 5u);
  EXPECT_EQ(f.rows.front().event_name, "LKJ开始");
  EXPECT_EQ(f.rows.back().event_name, "LKJ结束");
  // The real vocabulary is known: no warning (an unknown word would be one).
  EXPECT_EQ(f.warning_count, 0) << (f.warnings.empty() ? "" : f.warnings.front().message);
}

}  // namespace
}  // namespace ltd::ingest
