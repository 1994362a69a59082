// `ltdscore optimize` refuses out-of-range, NaN and infinite numbers at the
// command line (exit 2, the option named on stderr) before touching the store.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/store/store_proc_util.h"

namespace ltd {
namespace {

using testutil::run;

TEST(OptimizeCli, RefusesBadNumbersNamingTheOption) {
  testutil::TempDir dir;
  const std::string db = dir.file("s.db");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"--reduction", "1e6"},       {"--reduction", "10"},        {"--entry-speed", "-5"},
      {"--entry-speed", "1e308"},   {"--entry-speed", "nan"},     {"--entry-speed", "inf"},
      {"--approach-m", "1e12"},     {"--approach-m", "-1"},       {"--locotrol-delay", "NaN"},
      {"--hold-eb", "1.5"},         {"--alpha1", "-1"},           {"--alpha2", "inf"},
      {"--alpha3", "1e300"},        {"--t-goal", "0"},            {"--t-goal-length", "nan"},
      {"--search-dt", "nan"},       {"--dt", "1e-300"},           {"--baseline", "70,31,nan,0.9"},
      {"--baseline", "70,31,0.9,2"}, {"--scene-index", "-3"},      {"--entry-speed", "0x10"},
      {"--baseline", "31,70,0.9,0.9"}, {"--baseline", "50,50,0.9,0.9"}};  // v_B <= v_C
  for (const auto& [opt, val] : bad) {
    auto r = run({LTDSCORE_BIN, "optimize", "--db", db, "--line", "daqin-demo", "--scene-index",
                  "0", opt, val});
    EXPECT_EQ(r.exit_code, 2) << opt << " " << val << ": " << r.err;
    EXPECT_NE(r.err.find(opt), std::string::npos) << opt << " " << val << ": " << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(db)) << "a refused command created the store";
}

TEST(OptimizeCli, HelpDocumentsTheRanges) {
  auto r = run({LTDSCORE_BIN, "optimize", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("[1 - 120]"), std::string::npos) << r.out;     // --entry-speed
  EXPECT_NE(r.out.find("[50 - 170]"), std::string::npos) << r.out;    // --reduction
  EXPECT_NE(r.out.find("[0 - 50000]"), std::string::npos) << r.out;   // --approach-m
}

}  // namespace
}  // namespace ltd
