#pragma once
// Time is int64_t nanoseconds everywhere (EuRoC timestamps are ns since the epoch);
// doubles in seconds appear only at the edges (rates, durations in reports).

#include <cmath>
#include <cstdint>

namespace perch::core {

constexpr int64_t kNsPerSecond = 1'000'000'000;

constexpr double NsToSeconds(int64_t t_ns) { return static_cast<double>(t_ns) * 1e-9; }

inline int64_t SecondsToNs(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e9)); }

}  // namespace perch::core
