#pragma once
// The LKJ exports of a generated fleet directory (`ltdscore generate --out
// DIR`): every regular file but the truth files and hidden ones, sorted.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

inline std::vector<std::filesystem::path> fleet_records(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (e.is_regular_file() && n.find(".truth.json") == std::string::npos && n[0] != '.')
      files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}
