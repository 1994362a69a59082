// Stored names are valid UTF-8 (docs/store.md "File names"): a file whose name
// is not UTF-8 (from a directory, or an upload's name) is stored with U+FFFD
// for each bad byte and the original bytes as hex in the trip's facts, so
// `trips --json` never fails on stored data.
#include <gtest/gtest.h>

#include <cstdio>

#include "ingest/encoding.h"
#include "tests/service/score_test_util.h"

namespace ltd::score_test {
namespace {

std::string run_cli(const std::string& args, int* exit_code) {
  std::string out;
  FILE* p = ::popen((std::string(LTDSCORE_BIN) + " " + args + " 2>/dev/null").c_str(), "r");
  if (!p) return "popen failed";
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  *exit_code = ::pclose(p);
  return out;
}

TEST(FileNames, IngestJsonReportOfANonUtf8NameIsJson) {
  TempDir dir;
  const fs::path file = dir.path() / "bad\xFF\xFE.0302";
  {
    std::ofstream out(file, std::ios::binary);
    out << read_file(fixture("trip_utf8.csv"));
  }
  const fs::path rejected = dir.path() / "worse\xFF.csv";
  {
    std::ofstream out(rejected, std::ios::binary);
    out << "not an export\n";
  }
  const std::string db = (dir.path() / "store.db").string();
  int rc = -1;
  const std::string text =
      run_cli("ingest '" + file.string() + "' '" + rejected.string() + "' --db " + db + " --json", &rc);
  const auto j = nlohmann::json::parse(text);  // throws if the report is not JSON
  ASSERT_EQ(j["files"].size(), 2u) << text;
  EXPECT_EQ(j["files"][0]["status"], "ingested");
  EXPECT_NE(j["files"][0]["path"].get<std::string>().find("bad\xEF\xBF\xBD\xEF\xBF\xBD.0302"),
            std::string::npos);
  EXPECT_EQ(j["files"][1]["status"], "rejected");
  EXPECT_EQ(ingest::find_invalid_utf8(j["files"][1]["error"].get<std::string>()),
            std::string_view::npos);
}

TEST(FileNames, NonUtf8NamesAreStoredAsValidUtf8WithTheBytesKept) {
  TempDir dir;
  const fs::path file = dir.path() / "bad\xFF\xFE.0302";
  {
    std::ofstream out(file, std::ios::binary);
    out << read_file(fixture("trip_utf8.csv"));
  }
  const std::string db = (dir.path() / "store.db").string();
  {
    store::Store st(db);
    const auto r = ingest::ingest_file(st, file);
    ASSERT_EQ(r.status, ingest::IngestStatus::kIngested) << r.error;
    // An upload's name goes the same way (ingest_bytes with the name given).
    const auto u = ingest::ingest_bytes(st, fixture_variant("3100"), "up\xC3(load.csv");
    ASSERT_EQ(u.status, ingest::IngestStatus::kIngested) << u.error;
  }
  int rc = -1;
  const std::string text = run_cli("trips --db " + db + " --json", &rc);
  EXPECT_EQ(rc, 0) << text;
  const auto j = nlohmann::json::parse(text);
  ASSERT_EQ(j["trips"].size(), 2u);
  EXPECT_EQ(j["trips"][0]["file_name"], "bad\xEF\xBF\xBD\xEF\xBF\xBD.0302");
  EXPECT_EQ(j["trips"][1]["file_name"], "up\xEF\xBF\xBD(load.csv");
  auto fact = [](const nlohmann::json& trip, const std::string& key) {
    for (const auto& f : trip["facts"])
      if (f[0] == key) return f[1].get<std::string>();
    return std::string("(none)");
  };
  EXPECT_EQ(fact(j["trips"][0], "file_name_hex"), "626164fffe2e30333032");
  EXPECT_EQ(fact(j["trips"][1], "file_name_hex"), "7570c3286c6f61642e637376");
  // A valid name gets no such fact.
  {
    store::Store st(db);
    ASSERT_EQ(ingest::ingest_bytes(st, fixture_variant("3101"), "好.csv").status,
              ingest::IngestStatus::kIngested);
  }
  const auto j2 = nlohmann::json::parse(run_cli("trips --db " + db + " --json", &rc));
  EXPECT_EQ(j2["trips"][2]["file_name"], "好.csv");
  EXPECT_EQ(fact(j2["trips"][2], "file_name_hex"), "(none)");
  // Every stored name is well-formed UTF-8.
  store::Store st(db);
  for (const std::string& name : rows(st.db(), "SELECT name FROM files"))
    EXPECT_EQ(ingest::find_invalid_utf8(name), std::string_view::npos) << name;
}

}  // namespace
}  // namespace ltd::score_test
