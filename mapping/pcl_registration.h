#pragma once
// The PCL registration baselines behind RegistrationMethod::kPclNonLinearIcp and kPclGicp.
// Plain Eigen types in, so PCL's headers stay inside pcl_registration.cc.

#include "core/se3.h"
#include "mapping/point_cloud.h"
#include "mapping/registration.h"

namespace perch::mapping {

struct PclAlignment {
  core::SE3d T_target_source;
  bool converged = false;
  int iterations = 0;
};

// `target` and `source` finite and non-empty; uses max_correspondence_distance_m,
// max_iterations, the epsilons and (GICP) normal_neighbors of `config`.
PclAlignment AlignWithPcl(const PointCloud& target, const PointCloud& source,
                          const core::SE3d& T_target_source_guess,
                          const RegistrationConfig& config);

}  // namespace perch::mapping
