// Wall-clock timing shared by every stage: the one steady-clock helper that the reports' seconds
// are measured with.
#pragma once

#include <chrono>

namespace tait {

/// The clock every report's seconds come from (monotonic: never jumps with the system time).
using Clock = std::chrono::steady_clock;

/// Seconds elapsed on Clock since `start`.
inline double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

} // namespace tait
