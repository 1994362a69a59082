#pragma once
// The 13 rules the analysis had before the depot check list (docs/analysis.md
// §4, now items of engine/analysis/checks.h under the same ids): the tests of
// those rules judge their hits only; the list's other items have their own
// fixtures (checks_test.cpp).
#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "engine/analysis/rules.h"

namespace ltd::analysis::testing {

inline std::vector<RuleViolation> former_rules(std::vector<RuleViolation> v) {
  static const std::set<std::string> kIds = {
      "release_speed_low",      "initial_reduction_low", "cumulative_reduction_high",
      "recharge_incomplete",    "eb_full_level",         "overspeed",
      "coupler_force_high",     "powering_after_release", "emergency_application",
      "dragging_brake",         "pipe_over_standard",    "pipe_low_moving",
      "neutral_section_handle"};
  v.erase(std::remove_if(v.begin(), v.end(), [](const RuleViolation& x) { return !kIds.count(x.rule); }),
          v.end());
  return v;
}

}  // namespace ltd::analysis::testing
