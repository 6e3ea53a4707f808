// core/imu_segment.h is tested here, beside the preintegration that consumes it.

#include "core/imu_segment.h"

#include <gtest/gtest.h>

#include <deque>
#include <string>
#include <vector>

namespace perch::core {
namespace {

ImuSample Sample(int64_t t_ns, double value) {
  ImuSample sample;
  sample.t_ns = t_ns;
  sample.gyro = Eigen::Vector3d(value, -value, 2 * value);
  sample.accel = Eigen::Vector3d(10 * value, 1.0, -value);
  return sample;
}

// Samples every 5 ms whose values are linear in time (value = t in ms).
std::vector<ImuSample> Buffer() {
  std::vector<ImuSample> buffer;
  for (int64_t t_ms = 0; t_ms <= 50; t_ms += 5) buffer.push_back(Sample(t_ms * 1'000'000, t_ms));
  return buffer;
}

TEST(ImuSegmentTest, InterpolatesTheEnds) {
  const ImuSegment segment = CutImuSegment(Buffer(), 7'000'000, 21'500'000);
  EXPECT_EQ(segment.t0_ns, 7'000'000);
  EXPECT_EQ(segment.t1_ns, 21'500'000);
  std::vector<int64_t> times;
  for (const ImuSample& sample : segment.samples) times.push_back(sample.t_ns);
  EXPECT_EQ(times,
            (std::vector<int64_t>{7'000'000, 10'000'000, 15'000'000, 20'000'000, 21'500'000}));
  const ImuSample expected_start = Sample(7'000'000, 7.0);
  EXPECT_TRUE(segment.samples.front().gyro.isApprox(expected_start.gyro, 1e-15));
  EXPECT_TRUE(segment.samples.front().accel.isApprox(expected_start.accel, 1e-15));
  EXPECT_TRUE(segment.samples.back().gyro.isApprox(Sample(0, 21.5).gyro, 1e-15));
}

TEST(ImuSegmentTest, KeepsSamplesOnTheEndsAndTilesTheBuffer) {
  const std::vector<ImuSample> samples = Buffer();
  const std::deque<ImuSample> buffer(samples.begin(), samples.end());
  const ImuSegment first = CutImuSegment(buffer, 0, 10'000'000);
  ASSERT_EQ(first.samples.size(), 3u);
  EXPECT_EQ(first.samples.front().gyro, buffer.front().gyro);
  EXPECT_EQ(first.samples.back().t_ns, 10'000'000);
  const ImuSegment second = CutImuSegment(buffer, 10'000'000, 50'000'000);
  EXPECT_EQ(second.samples.size(), 9u);
  EXPECT_EQ(second.samples.front().accel, first.samples.back().accel);
  EXPECT_EQ(second.samples.back().t_ns, 50'000'000);
}

TEST(ImuSegmentTest, SegmentWithinOneSampleGap) {
  const ImuSegment segment = CutImuSegment(Buffer(), 11'000'000, 13'000'000);
  ASSERT_EQ(segment.samples.size(), 2u);
  EXPECT_TRUE(segment.samples[0].gyro.isApprox(Sample(0, 11.0).gyro, 1e-15));
  EXPECT_TRUE(segment.samples[1].gyro.isApprox(Sample(0, 13.0).gyro, 1e-15));
}

std::string CutError(const std::vector<ImuSample>& buffer, int64_t t0_ns, int64_t t1_ns) {
  try {
    CutImuSegment(buffer, t0_ns, t1_ns);
  } catch (const DegenerateInputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ImuSegmentTest, RejectsEmptyIntervalsAndUncoveredTimes) {
  EXPECT_EQ(CutError(Buffer(), 5, 5), "IMU segment needs t1 > t0 (got t0 = 5 ns, t1 = 5 ns)");
  EXPECT_EQ(CutError(Buffer(), 10'000'000, 50'000'001),
            "IMU buffer [0, 50000000] ns does not cover the segment [10000000, 50000001] ns");
  EXPECT_EQ(CutError(Buffer(), -1, 5),
            "IMU buffer [0, 50000000] ns does not cover the segment "
            "[-1, 5] ns");
  EXPECT_EQ(CutError({}, 0, 5), "empty IMU buffer does not cover the segment [0, 5] ns");
}

}  // namespace
}  // namespace perch::core
