#include "factors/imu_factor.h"

namespace perch::factors {

ImuFactor ImuFactor::FromPreintegration(const ImuPreintegration& preintegration) {
  const Matrix15d sqrt_information =
      SqrtInformationFromCovariance(preintegration.FactorCovariance());
  return ImuFactor(preintegration.preintegrated(), sqrt_information,
                   preintegration.calibration().T_body_imu, preintegration.gravity_world());
}

ceres::CostFunction* ImuFactor::CreateCostFunction(const ImuFactor& factor) {
  return new ceres::AutoDiffCostFunction<ImuFactor, 15, 7, 3, 3, 3, 7, 3, 3, 3>(
      new ImuFactor(factor));
}

}  // namespace perch::factors
