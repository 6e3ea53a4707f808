#pragma once
// Wall-clock durations for timing tables, on the steady clock (immune to clock changes).

#include <chrono>

namespace perch::core {

using SteadyClock = std::chrono::steady_clock;

inline double SecondsSince(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

inline double MsSince(SteadyClock::time_point start) { return 1e3 * SecondsSince(start); }

}  // namespace perch::core
