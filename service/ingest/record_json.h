#pragma once
// The JSON texts the ingest stores beside the typed columns (docs/store.md):
// files.columns, trips.facts and records.extra. Hand-written (no DOM) because
// records.extra is encoded once per row on the ingest's hot path.
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ltd::ingest {

// Appends `s` as a JSON string literal (RFC 8259 escaping; UTF-8 passed through).
void append_json_string(std::string& out, std::string_view s);

// [[key, value], ...]: keeps order and repeated keys exactly as found (trips.facts).
std::string pairs_json(const std::vector<std::pair<std::string, std::string>>& pairs);

// {"column": "raw text", ...} into `out` (records.extra). A name repeated in the
// header keeps every column: the k-th column of one name is stored under "name#k"
// (k >= 2; docs/store.md).
void extra_json(std::string& out,
                std::span<const std::pair<std::string_view, std::string_view>> extra);

// ["name", ...] (files.columns).
std::string columns_json(const std::vector<std::string>& cols);

}  // namespace ltd::ingest
