#pragma once
// The files an `ingest` of files and directories reads, in the order it reads them.
#include <filesystem>
#include <string>
#include <vector>

namespace ltd::ingest {

// Expands files and directories into the files to ingest: directories are
// walked recursively in sorted (byte-wise path) order, hidden entries (name
// starting with '.') and generator truth files (*.truth.json) skipped, only
// regular files kept. A given path that does not exist is kept as is
// (ingest_file reports it rejected). Throws std::filesystem::filesystem_error
// when a directory cannot be walked.
std::vector<std::filesystem::path> expand_inputs(const std::vector<std::string>& paths);

}  // namespace ltd::ingest
