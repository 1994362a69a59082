#pragma once
// The checks config file (docs/checks.md "Checks config"): a depot's threshold
// overrides by option name and its optional tables (depot stations, neutral
// sections). Strict: an unknown key, a wrong type, a non-finite or negative
// number is refused with the file, the byte offset or JSON path, and why.
#include <stdexcept>
#include <string>
#include <string_view>

#include "engine/analysis/checks.h"
#include "engine/analysis/rules.h"

namespace ltd::store {

class ChecksConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Applies the JSON text `text` (named `file` in messages) to the options.
void apply_checks_config(std::string_view text, const std::string& file,
                         analysis::RuleOptions& rules, analysis::CheckOptions& checks);
// Reads `path` and applies it; ChecksConfigError when unreadable or invalid.
void load_checks_config(const std::string& path, analysis::RuleOptions& rules,
                        analysis::CheckOptions& checks);

}  // namespace ltd::store
