#include "mapping/pcl_registration.h"

#include <glog/logging.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp_nl.h>

#include <cmath>

namespace perch::mapping {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

PclCloud::Ptr ToPcl(const PointCloud& cloud) {
  PclCloud::Ptr out(new PclCloud);
  out->reserve(cloud.size());
  for (const Eigen::Vector3f& p : cloud) out->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return out;
}

// PCL keeps the iteration count protected.
template <class Base>
class Counted : public Base {
 public:
  int iterations() const { return this->nr_iterations_; }
};

template <class Method>
PclAlignment Run(Method& method, const PointCloud& target, const PointCloud& source,
                 const core::SE3d& guess, const RegistrationConfig& config) {
  method.setInputTarget(ToPcl(target));
  method.setInputSource(ToPcl(source));
  method.setMaxCorrespondenceDistance(config.max_correspondence_distance_m);
  method.setMaximumIterations(config.max_iterations);
  // PCL compares the squared translation and the cosine of the rotation angle.
  method.setTransformationEpsilon(config.translation_epsilon_m * config.translation_epsilon_m);
  method.setTransformationRotationEpsilon(std::cos(config.rotation_epsilon_deg * kDegToRad));
  PclCloud aligned;
  method.align(aligned, guess.matrix().cast<float>());
  PclAlignment result;
  result.converged = method.hasConverged();
  result.iterations = method.iterations();
  result.T_target_source =
      core::SE3d::FromMatrix(method.getFinalTransformation().template cast<double>());
  return result;
}

}  // namespace

PclAlignment AlignWithPcl(const PointCloud& target, const PointCloud& source,
                          const core::SE3d& T_target_source_guess,
                          const RegistrationConfig& config) {
  switch (config.method) {
    case RegistrationMethod::kPclNonLinearIcp: {
      Counted<pcl::IterativeClosestPointNonLinear<pcl::PointXYZ, pcl::PointXYZ>> icp;
      return Run(icp, target, source, T_target_source_guess, config);
    }
    case RegistrationMethod::kPclGicp: {
      Counted<pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>> gicp;
      gicp.setCorrespondenceRandomness(config.normal_neighbors);
      return Run(gicp, target, source, T_target_source_guess, config);
    }
    case RegistrationMethod::kPointToPlane:
      break;
  }
  LOG(FATAL) << "AlignWithPcl called with a non-PCL method";
  return {};
}

}  // namespace perch::mapping
