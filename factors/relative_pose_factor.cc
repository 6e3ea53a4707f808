#include "factors/relative_pose_factor.h"

#include <array>

namespace perch::factors {

RelativePoseFactor::RelativePoseFactor(const core::SE3d& T_i_j_measured,
                                       const core::Matrix6d& information)
    : q_j_i_measured_(T_i_j_measured.quaternion().conjugate()),
      p_i_j_measured_(T_i_j_measured.translation()),
      sqrt_information_(SqrtInformationFromInformation(information)) {}

ceres::CostFunction* RelativePoseFactor::Create(const core::SE3d& T_i_j_measured,
                                                const core::Matrix6d& information) {
  return new ceres::AutoDiffCostFunction<RelativePoseFactor, 6, kPoseSize, kPoseSize>(
      new RelativePoseFactor(T_i_j_measured, information));
}

ceres::CostFunction* RelativePoseFactor::Create(const core::RelativePoseMeasurement& measurement) {
  return Create(measurement.T_from_to, measurement.information);
}

namespace {

class FixedFromRelativePoseFactor {
 public:
  FixedFromRelativePoseFactor(const core::SE3d& T_world_i, const core::SE3d& T_i_j_measured,
                              const core::Matrix6d& information)
      : pose_world_i_(PoseToArray(T_world_i)), factor_(T_i_j_measured, information) {}

  template <typename T>
  bool operator()(const T* pose_world_j, T* residual) const {
    T pose_world_i[kPoseSize];
    for (int k = 0; k < kPoseSize; ++k) pose_world_i[k] = T(pose_world_i_[k]);
    return factor_(pose_world_i, pose_world_j, residual);
  }

 private:
  std::array<double, kPoseSize> pose_world_i_;
  RelativePoseFactor factor_;
};

}  // namespace

ceres::CostFunction* RelativePoseFactor::CreateFromFixed(const core::SE3d& T_world_i,
                                                         const core::SE3d& T_i_j_measured,
                                                         const core::Matrix6d& information) {
  return new ceres::AutoDiffCostFunction<FixedFromRelativePoseFactor, 6, kPoseSize>(
      new FixedFromRelativePoseFactor(T_world_i, T_i_j_measured, information));
}

}  // namespace perch::factors
