#pragma once
// Wall-clock intervals for the timings the batch, the ingest and the optimiser
// report: seconds on the monotonic clock since a time point taken with
// util::Clock::now().
#include <chrono>

namespace ltd::util {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace ltd::util
