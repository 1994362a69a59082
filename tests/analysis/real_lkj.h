#pragma once
// The shared real LKJ export (../shared/data/real-lkj/ beside the source root,
// README there): tests that read it skip, saying why, when it is absent.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace ltd::testing {

inline std::filesystem::path real_lkj_dir() {
  return std::filesystem::path(LTD_SOURCE_DIR) / ".." / "shared" / "data" / "real-lkj";
}

// 1906_23501_2118982_001.csv: train 3501, 1,529 t, 50 cars, route 5, 2023-06-04.
inline std::filesystem::path real_trip_csv() {
  return real_lkj_dir() / "1906_23501_2118982_001.csv";
}

inline std::string read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace ltd::testing

// In a TEST body: GTEST_SKIP when the real export is not there.
#define LTD_REQUIRE_REAL_TRIP()                                                          \
  do {                                                                                   \
    if (!std::filesystem::exists(::ltd::testing::real_trip_csv()))                       \
      GTEST_SKIP() << ::ltd::testing::real_trip_csv().string()                           \
                   << " absent: the shared real LKJ export is not beside this checkout"; \
  } while (0)
