#pragma once
// The whole content of a test input file (fixtures, generated records, truth
// JSON), bytes as they are; an unreadable file is an empty string, which the
// caller's parse then rejects with its own message.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace ltd::testutil {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace ltd::testutil
