#include "factors/relative_pose_factor.h"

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

}  // namespace perch::factors
