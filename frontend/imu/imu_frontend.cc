#include "frontend/imu/imu_frontend.h"

#include <utility>

#include "core/lie.h"
#include "core/time.h"

namespace perch::frontend {

ImuFrontend::ImuFrontend(std::vector<core::ImuSample> samples,
                         const core::ImuCalibration& calibration)
    : samples_(std::move(samples)), calibration_(calibration) {}

std::optional<core::ImuSegment> ImuFrontend::CutCameraInterval(int64_t t0_ns, int64_t t1_ns) const {
  const int64_t t0_imu_ns = t0_ns - time_offset_ns_;
  const int64_t t1_imu_ns = t1_ns - time_offset_ns_;
  // Checked here so that a gap is an answer, not an exception (CutImuSegment throws).
  if (t1_imu_ns <= t0_imu_ns || samples_.empty() || samples_.front().t_ns > t0_imu_ns ||
      samples_.back().t_ns < t1_imu_ns) {
    return std::nullopt;
  }
  return core::CutImuSegment(samples_, t0_imu_ns, t1_imu_ns);
}

std::optional<Eigen::Quaterniond> ImuFrontend::GyroRotation(
    int64_t t0_ns, int64_t t1_ns, const Eigen::Vector3d& gyro_bias) const {
  const std::optional<core::ImuSegment> segment = CutCameraInterval(t0_ns, t1_ns);
  if (!segment) return std::nullopt;
  Eigen::Quaterniond q_imu = Eigen::Quaterniond::Identity();
  for (size_t i = 1; i < segment->samples.size(); ++i) {
    const core::ImuSample& a = segment->samples[i - 1];
    const core::ImuSample& b = segment->samples[i];
    const Eigen::Vector3d omega = 0.5 * (a.gyro + b.gyro) - gyro_bias;
    q_imu = q_imu * core::ExpSO3(Eigen::Vector3d(omega * core::NsToSeconds(b.t_ns - a.t_ns)));
  }
  const Eigen::Quaterniond q_body_imu = calibration_.T_body_imu.quaternion();
  return (q_body_imu * q_imu * q_body_imu.conjugate()).normalized();
}

}  // namespace perch::frontend
