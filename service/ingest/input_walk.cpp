#include "service/ingest/input_walk.h"

#include <algorithm>

namespace ltd::ingest {

std::vector<std::filesystem::path> expand_inputs(const std::vector<std::string>& paths) {
  namespace fs = std::filesystem;
  std::vector<fs::path> out;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (!fs::is_directory(p, ec)) {
      out.emplace_back(p);
      continue;
    }
    std::vector<fs::path> found;
    auto it = fs::recursive_directory_iterator(p, fs::directory_options::none, ec);
    if (ec) throw fs::filesystem_error("cannot walk directory", fs::path(p), ec);
    for (auto end = fs::recursive_directory_iterator(); it != end; it.increment(ec)) {
      if (ec) throw fs::filesystem_error("cannot walk directory", fs::path(p), ec);
      const std::string fn = it->path().filename().string();
      if (!fn.empty() && fn[0] == '.') {
        if (it->is_directory(ec)) it.disable_recursion_pending();
        continue;
      }
      // The generator's ground truth (<stem>.truth.json) sits beside the
      // records it describes: not an export, so a directory walk skips it.
      const bool truth = fn.size() > 11 && fn.compare(fn.size() - 11, 11, ".truth.json") == 0;
      if (!truth && it->is_regular_file(ec)) found.push_back(it->path());
    }
    std::sort(found.begin(), found.end(),
              [](const fs::path& a, const fs::path& b) { return a.string() < b.string(); });
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

}  // namespace ltd::ingest
