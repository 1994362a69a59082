#pragma once
// Locomotive type names as exports write them (和谐电1C, 韶山4改, hxd1) -> the type
// code of data/vehicles/locomotives.json (HXD1C, SS4G, HXD1). Table and rules:
// data/lkj/loco_aliases.json (embedded). See docs/lkj-format.md "Trip header".
#include <optional>
#include <string>
#include <string_view>

namespace ltd::ingest {

// The type code for `name`, or nullopt when the name cannot be resolved (it is then
// kept as written and the parse warns).
std::optional<std::string> canonical_loco_type(std::string_view name);

}  // namespace ltd::ingest
