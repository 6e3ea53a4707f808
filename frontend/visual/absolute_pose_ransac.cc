#include "frontend/visual/absolute_pose_ransac.h"

#include <cmath>
#include <memory>
#include <opengv/absolute_pose/CentralAbsoluteAdapter.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/absolute_pose/AbsolutePoseSacProblem.hpp>

namespace perch::frontend {

AbsolutePoseResult SolveAbsolutePoseRansac(const std::vector<Eigen::Vector3d>& bearings,
                                           const std::vector<Eigen::Vector3d>& p_world,
                                           AbsolutePoseAlgorithm algorithm, double threshold_px,
                                           double focal_px, int max_iterations) {
  using Problem = opengv::sac_problems::absolute_pose::AbsolutePoseSacProblem;
  AbsolutePoseResult result;
  const size_t minimal = algorithm == AbsolutePoseAlgorithm::kEpnp ? 6 : 4;
  if (bearings.size() != p_world.size() || bearings.size() < minimal) return result;
  const opengv::bearingVectors_t rays(bearings.begin(), bearings.end());
  const opengv::points_t points(p_world.begin(), p_world.end());
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(rays, points);
  const auto solver = algorithm == AbsolutePoseAlgorithm::kEpnp ? Problem::EPNP : Problem::KNEIP;
  opengv::sac::Ransac<Problem> ransac;
  ransac.sac_model_ = std::make_shared<Problem>(adapter, solver, /*randomSeed=*/false);
  ransac.threshold_ = 1.0 - std::cos(std::atan(threshold_px / focal_px));
  ransac.max_iterations_ = max_iterations;
  if (!ransac.computeModel() || ransac.inliers_.size() < minimal) return result;
  // OpenGV's model is [R_world_cam | p_world_cam].
  const opengv::transformation_t& model = ransac.model_coefficients_;
  result.ok = true;
  result.T_world_cam = core::SE3d(Eigen::Matrix3d(model.leftCols<3>()), model.col(3));
  result.inliers = ransac.inliers_;
  result.iterations = ransac.iterations_;
  return result;
}

}  // namespace perch::frontend
