#include "mapping/registration.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/config.h"
#include "mapping/pcl_registration.h"
#include "mapping/plane_target.h"

namespace perch::mapping {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

std::string Count(size_t n) { return std::to_string(n); }

}  // namespace

void RegistrationConfig::Validate() const {
  using core::RequireConfig;
  RequireConfig(voxel_size_m >= 0.0, "voxel_size_m",
                "must be non-negative (got " + std::to_string(voxel_size_m) + ")");
  RequireConfig(max_correspondence_distance_m > 0.0, "max_correspondence_distance_m",
                "must be positive (got " + std::to_string(max_correspondence_distance_m) + ")");
  RequireConfig(max_iterations >= 1, "max_iterations",
                "must be at least 1 (got " + std::to_string(max_iterations) + ")");
  RequireConfig(translation_epsilon_m > 0.0, "translation_epsilon_m", "must be positive");
  RequireConfig(rotation_epsilon_deg > 0.0, "rotation_epsilon_deg", "must be positive");
  RequireConfig(normal_neighbors >= 3, "normal_neighbors",
                "must be at least 3 (got " + std::to_string(normal_neighbors) + ")");
  RequireConfig(normal_radius_m > 0.0, "normal_radius_m", "must be positive");
  RequireConfig(robust_scale_m >= 0.0, "robust_scale_m", "must be non-negative");
  RequireConfig(max_source_points >= 0, "max_source_points", "must be non-negative");
  RequireConfig(min_points >= 6, "min_points",
                "must be at least 6 (got " + std::to_string(min_points) + ")");
  RequireConfig(min_inliers >= 6, "min_inliers",
                "must be at least 6 (got " + std::to_string(min_inliers) + ")");
  RequireConfig(min_inlier_fraction >= 0.0 && min_inlier_fraction <= 1.0, "min_inlier_fraction",
                "must be in [0, 1] (got " + std::to_string(min_inlier_fraction) + ")");
  RequireConfig(min_sigma_m > 0.0, "min_sigma_m", "must be positive");
  RequireConfig(intensity_weight_m >= 0.0, "intensity_weight_m", "must be non-negative");
  core::ValidateSection("degeneracy", degeneracy);
}

const char* RegistrationMethodName(RegistrationMethod method) {
  switch (method) {
    case RegistrationMethod::kPointToPlane:
      return "point_to_plane";
    case RegistrationMethod::kPclNonLinearIcp:
      return "pcl_nl_icp";
    case RegistrationMethod::kPclGicp:
      return "pcl_gicp";
  }
  return "?";
}

struct CloudRegistration::Target {
  PointCloud points;  // finite, downsampled
  PlaneTarget planes;

  Target(PointCloud filtered, Intensities intensities, const RegistrationConfig& config)
      : points(std::move(filtered)),
        planes(points, config.normal_neighbors, config.normal_radius_m, std::move(intensities)) {}
};

namespace {

// Every k-th point (and its intensity), so that at most max_points remain (0 = all).
void EvenSubsample(int max_points, PointCloud* cloud, Intensities* intensities) {
  if (max_points <= 0 || cloud->size() <= static_cast<size_t>(max_points)) return;
  const double stride = static_cast<double>(cloud->size()) / max_points;
  for (size_t i = 0; i < static_cast<size_t>(max_points); ++i) {
    const size_t k = static_cast<size_t>(static_cast<double>(i) * stride);
    (*cloud)[i] = (*cloud)[k];
    if (!intensities->empty()) (*intensities)[i] = (*intensities)[k];
  }
  cloud->resize(max_points);
  if (!intensities->empty()) intensities->resize(max_points);
}

DegeneracyAnalysis Analyze(const PointToPlaneSystem& system, const core::Matrix6d& information,
                           double normalizer, const DegeneracyConfig& config) {
  const double lever_arm_m =
      std::max(1e-3, std::sqrt(system.lever_arm_sq_sum / std::max(1, system.num_inliers)));
  return AnalyzeDegeneracy(information, lever_arm_m, normalizer, config);
}

// Gauss-Newton on the point-to-plane cost; returns false with `failure` set when it stops
// early.
bool RunPointToPlane(PlaneTarget& target, const PointCloud& source, const Intensities& intensities,
                     const RegistrationConfig& config, RegistrationResult* result) {
  const double rotation_epsilon_rad = config.rotation_epsilon_deg * kDegToRad;
  PointToPlaneOptions options{config.max_correspondence_distance_m,
                              config.max_correspondence_distance_m, config.intensity_weight_m};
  std::vector<int> matches;
  for (int iteration = 1; iteration <= config.max_iterations; ++iteration) {
    const PointToPlaneSystem system =
        target.Linearize(source, intensities, result->T_target_source, options, &matches);
    options.robust_scale_m = std::max(config.robust_scale_m, 0.5 * options.robust_scale_m);
    result->iterations = iteration;
    if (system.num_inliers < config.min_inliers) {
      result->failure = "only " + Count(system.num_inliers) + " correspondences at iteration " +
                        std::to_string(iteration) + " (min_inliers " +
                        std::to_string(config.min_inliers) + ")";
      return false;
    }
    const DegeneracyAnalysis analysis = Analyze(
        system, system.hessian(), system.geometric.direction_sum + system.photometric.direction_sum,
        config.degeneracy);
    if (analysis.rank == 0) {
      result->failure = "the correspondences constrain no direction";
      return false;
    }
    const core::Vector6d step = WellConstrainedStep(analysis, system.gradient());
    const Eigen::Vector3d dp = step.head<3>();
    const Eigen::Vector3d dtheta = step.tail<3>();
    result->T_target_source = result->T_target_source * core::SE3d(core::ExpSO3(dtheta), dp);
    if (dp.norm() < config.translation_epsilon_m && dtheta.norm() < rotation_epsilon_rad) {
      return true;
    }
  }
  result->failure = "no convergence in " + std::to_string(config.max_iterations) + " iterations";
  return false;
}

// The noise level of a kind of residual: their weighted RMS, floored.
double Sigma(const ResidualSums& sums, double min_sigma) {
  const double variance = sums.weighted_residual_sq_sum / sums.weight_sum;
  return std::sqrt(std::max(variance, min_sigma * min_sigma));
}

// Residuals, inliers and information at the final pose, with the final kernel scale.
void Evaluate(PlaneTarget& target, const PointCloud& source, const Intensities& intensities,
              const RegistrationConfig& config, RegistrationResult* result) {
  const PointToPlaneSystem system = target.Linearize(
      source, intensities, result->T_target_source,
      {config.max_correspondence_distance_m, config.robust_scale_m, config.intensity_weight_m});
  result->num_inliers = system.num_inliers;
  result->inlier_fraction =
      source.empty() ? 0.0 : static_cast<double>(system.num_inliers) / source.size();
  if (system.num_inliers == 0) return;
  result->rms_residual_m = std::sqrt(system.geometric.residual_sq_sum / system.num_inliers);
  result->sigma_m = Sigma(system.geometric, config.min_sigma_m);
  const double inv_variance = 1.0 / (result->sigma_m * result->sigma_m);
  result->information = system.geometric.hessian * inv_variance;
  double normalizer = system.geometric.direction_sum * inv_variance;
  result->num_photometric = system.photometric.count;
  if (system.photometric.count > 0) {
    result->rms_intensity =
        std::sqrt(system.photometric.residual_sq_sum / system.photometric.count) /
        config.intensity_weight_m;
    result->sigma_intensity_m = Sigma(system.photometric, config.min_sigma_m);
    const double inv_variance_i = 1.0 / (result->sigma_intensity_m * result->sigma_intensity_m);
    result->information += system.photometric.hessian * inv_variance_i;
    normalizer += system.photometric.direction_sum * inv_variance_i;
  }
  result->degeneracy = Analyze(system, result->information, normalizer, config.degeneracy);
}

}  // namespace

CloudRegistration::CloudRegistration(const RegistrationConfig& config)
    : config_(config), target_(std::make_unique<Target>(PointCloud(), Intensities(), config)) {}

CloudRegistration::~CloudRegistration() = default;

void CloudRegistration::SetTarget(const PointCloud& target, const Intensities& intensities) {
  Intensities downsampled;
  PointCloud points = VoxelDownsample(target, intensities, config_.voxel_size_m, &downsampled);
  target_ = std::make_unique<Target>(std::move(points), std::move(downsampled), config_);
}

RegistrationResult CloudRegistration::Align(const PointCloud& source_in,
                                            const core::SE3d& T_target_source_guess,
                                            const Intensities& intensities_in) {
  RegistrationResult result;
  result.T_target_source = T_target_source_guess;
  Intensities intensities;
  PointCloud source =
      VoxelDownsample(source_in, intensities_in, config_.voxel_size_m, &intensities);
  if (config_.method == RegistrationMethod::kPointToPlane) {
    EvenSubsample(config_.max_source_points, &source, &intensities);
  }
  result.num_source_points = static_cast<int>(source.size());
  result.num_target_points = static_cast<int>(target_->points.size());
  const std::string min_points = " (min_points " + std::to_string(config_.min_points) + ")";
  if (target_->points.size() < static_cast<size_t>(config_.min_points)) {
    result.failure = "target has " + Count(target_->points.size()) + " finite points" + min_points;
    return result;
  }
  if (source.size() < static_cast<size_t>(config_.min_points)) {
    result.failure = "source has " + Count(source.size()) + " finite points" + min_points;
    return result;
  }
  bool ok = true;
  if (config_.method == RegistrationMethod::kPointToPlane) {
    ok = RunPointToPlane(target_->planes, source, intensities, config_, &result);
  } else {
    const PclAlignment pcl = AlignWithPcl(target_->points, source, T_target_source_guess, config_);
    result.T_target_source = pcl.T_target_source;
    result.iterations = pcl.iterations;
    if (!pcl.converged) {
      result.failure = std::string(RegistrationMethodName(config_.method)) + " did not converge";
      ok = false;
    }
  }
  static const Intensities kNone;  // the PCL methods align geometry only
  Evaluate(target_->planes, source,
           config_.method == RegistrationMethod::kPointToPlane ? intensities : kNone, config_,
           &result);
  if (ok && result.inlier_fraction < config_.min_inlier_fraction) {
    result.failure = "inlier fraction " + std::to_string(result.inlier_fraction) +
                     " below min_inlier_fraction " + std::to_string(config_.min_inlier_fraction);
    ok = false;
  }
  if (ok && result.degeneracy.rank == 0) {
    result.failure = "the final alignment constrains no direction";
    ok = false;
  }
  result.converged = ok;
  return result;
}

RegistrationResult RegisterClouds(const PointCloud& target, const PointCloud& source,
                                  const core::SE3d& T_target_source_guess,
                                  const RegistrationConfig& config,
                                  const Intensities& target_intensities,
                                  const Intensities& source_intensities) {
  CloudRegistration registration(config);
  registration.SetTarget(target, target_intensities);
  return registration.Align(source, T_target_source_guess, source_intensities);
}

}  // namespace perch::mapping
