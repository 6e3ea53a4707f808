#pragma once
// The IMU samples between two keyframe times, the input of IMU preintegration
// (factors/imu_preintegration.h). A segment spans [t0_ns, t1_ns] exactly: its first sample
// is at t0_ns and its last at t1_ns, interpolated linearly between the neighbouring
// samples of the buffer when no sample falls on the keyframe time, so consecutive segments
// cut from one buffer tile the time axis without gaps or overlaps.

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/sensor_types.h"

namespace perch::core {

struct ImuSegment {
  int64_t t0_ns = 0;
  int64_t t1_ns = 0;
  std::vector<ImuSample> samples;  // strictly increasing t_ns, front at t0_ns, back at t1_ns
};

// The sample between a and b (a.t_ns < b.t_ns) at t_ns, linear in time.
inline ImuSample InterpolateImuSample(const ImuSample& a, const ImuSample& b, int64_t t_ns) {
  const double alpha = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  ImuSample sample;
  sample.t_ns = t_ns;
  sample.gyro = a.gyro + alpha * (b.gyro - a.gyro);
  sample.accel = a.accel + alpha * (b.accel - a.accel);
  return sample;
}

// Cuts [t0_ns, t1_ns] out of `buffer`, a random-access container of ImuSample with strictly
// increasing t_ns (std::vector, std::deque). Throws DegenerateInputError when t1_ns <= t0_ns
// or the buffer does not cover [t0_ns, t1_ns].
template <class SampleBuffer>
ImuSegment CutImuSegment(const SampleBuffer& buffer, int64_t t0_ns, int64_t t1_ns) {
  if (t1_ns <= t0_ns) {
    throw DegenerateInputError("IMU segment needs t1 > t0 (got t0 = " + std::to_string(t0_ns) +
                               " ns, t1 = " + std::to_string(t1_ns) + " ns)");
  }
  const std::string segment_span =
      "[" + std::to_string(t0_ns) + ", " + std::to_string(t1_ns) + "] ns";
  if (buffer.empty()) {
    throw DegenerateInputError("empty IMU buffer does not cover the segment " + segment_span);
  }
  if (buffer.front().t_ns > t0_ns || buffer.back().t_ns < t1_ns) {
    throw DegenerateInputError("IMU buffer [" + std::to_string(buffer.front().t_ns) + ", " +
                               std::to_string(buffer.back().t_ns) +
                               "] ns does not cover the segment " + segment_span);
  }
  const auto before = [](const ImuSample& sample, int64_t t_ns) { return sample.t_ns < t_ns; };
  // First samples at or after t0 and t1; both exist because the buffer covers the segment.
  auto first = std::lower_bound(buffer.begin(), buffer.end(), t0_ns, before);
  auto last = std::lower_bound(first, buffer.end(), t1_ns, before);

  ImuSegment segment;
  segment.t0_ns = t0_ns;
  segment.t1_ns = t1_ns;
  segment.samples.reserve(static_cast<size_t>(last - first) + 2);
  segment.samples.push_back(
      first->t_ns == t0_ns ? *first : InterpolateImuSample(*(first - 1), *first, t0_ns));
  for (auto it = first; it != last; ++it) {
    if (it->t_ns > t0_ns) segment.samples.push_back(*it);
  }
  segment.samples.push_back(last->t_ns == t1_ns ? *last
                                                : InterpolateImuSample(*(last - 1), *last, t1_ns));
  return segment;
}

}  // namespace perch::core
