#include "core/trajectory_alignment.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/error.h"
#include "core/time.h"

namespace perch::core {
namespace {

// Positions closer together than this carry no direction to align.
constexpr double kMinSpread_m = 1e-9;

std::string TimeRange(const Trajectory& trajectory, int64_t offset_ns) {
  char text[96];
  std::snprintf(text, sizeof(text), "[%.3f, %.3f] s",
                NsToSeconds(trajectory.front().t_ns + offset_ns),
                NsToSeconds(trajectory.back().t_ns + offset_ns));
  return text;
}

// Index of the ground-truth pose nearest to `t_ns` (the earlier one on a tie).
size_t NearestIndex(const Trajectory& ground_truth, int64_t t_ns) {
  const auto after =
      std::lower_bound(ground_truth.begin(), ground_truth.end(), t_ns,
                       [](const StampedPose& pose, int64_t t) { return pose.t_ns < t; });
  if (after == ground_truth.begin()) return 0;
  if (after == ground_truth.end()) return ground_truth.size() - 1;
  const auto before = after - 1;
  return static_cast<size_t>((after->t_ns - t_ns < t_ns - before->t_ns ? after : before) -
                             ground_truth.begin());
}

struct Candidate {
  size_t gt_index;
  size_t est_index;
  int64_t abs_dt_ns;
};

Eigen::Matrix3Xd Positions(const Trajectory& trajectory, size_t n) {
  Eigen::Matrix3Xd positions(3, n);
  for (size_t i = 0; i < n; ++i) positions.col(i) = trajectory[i].T_world_body.translation();
  return positions;
}

void RequireSpread(const Eigen::Matrix3Xd& centred, int rows, const char* what, const char* which) {
  const double spread = std::sqrt(centred.topRows(rows).squaredNorm() / centred.cols());
  if (spread >= kMinSpread_m) return;
  throw DegenerateInputError(std::string("cannot align: the ") + which + " positions have no " +
                             what + " spread (rms " + std::to_string(spread) + " m over " +
                             std::to_string(centred.cols()) + " poses)");
}

void FitUmeyama(const Eigen::Matrix3Xd& est_c, const Eigen::Matrix3Xd& gt_c, bool with_scale,
                AlignmentResult* result) {
  const double n = static_cast<double>(est_c.cols());
  const Eigen::Matrix3d cov = gt_c * est_c.transpose() / n;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  if (d(1) <= 1e-10 * d(0)) {
    throw DegenerateInputError(
        "cannot align: the matched positions are collinear or uncorrelated, so the rotation "
        "is undefined (" +
        std::to_string(est_c.cols()) + " poses)");
  }
  Eigen::Vector3d s = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2) = -1.0;
  result->R_gt_est = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
  if (with_scale) result->scale = d.dot(s) / (est_c.squaredNorm() / n);
}

void FitPositionYaw(const Eigen::Matrix3Xd& est_c, const Eigen::Matrix3Xd& gt_c,
                    AlignmentResult* result) {
  const Eigen::Matrix2d cov = gt_c.topRows<2>() * est_c.topRows<2>().transpose();
  // Maximizes sum_k gt_k . Rz(yaw) est_k over the yaw.
  const double sin_part = cov(1, 0) - cov(0, 1);
  const double cos_part = cov(0, 0) + cov(1, 1);
  if (std::hypot(sin_part, cos_part) <= 1e-12 * cov.norm()) {
    throw DegenerateInputError(
        "cannot align: the horizontal motions of estimate and ground truth do not determine "
        "a yaw (their 2D cross-covariance has no rotational part)");
  }
  const double yaw = std::atan2(sin_part, cos_part);
  // Written out so that roll and pitch are exactly zero.
  result->R_gt_est << std::cos(yaw), -std::sin(yaw), 0.0,  //
      std::sin(yaw), std::cos(yaw), 0.0,                   //
      0.0, 0.0, 1.0;
}

}  // namespace

MatchedTrajectories AssociateByTime(const Trajectory& ground_truth, const Trajectory& estimate,
                                    int64_t max_dt_ns, int64_t offset_ns) {
  std::vector<Candidate> kept;
  if (!ground_truth.empty()) {
    for (size_t k = 0; k < estimate.size(); ++k) {
      const int64_t t_ns = estimate[k].t_ns + offset_ns;
      const size_t i = NearestIndex(ground_truth, t_ns);
      const int64_t abs_dt_ns = std::abs(ground_truth[i].t_ns - t_ns);
      if (abs_dt_ns > max_dt_ns) continue;
      // Nearest indices never decrease, so a shared ground-truth pose is the last kept one.
      if (!kept.empty() && kept.back().gt_index == i) {
        if (abs_dt_ns < kept.back().abs_dt_ns) kept.back() = {i, k, abs_dt_ns};
        continue;
      }
      kept.push_back({i, k, abs_dt_ns});
    }
  }
  if (kept.empty()) {
    throw DegenerateInputError(
        "no estimate pose is within " + std::to_string(NsToSeconds(max_dt_ns)) +
        " s of a ground-truth pose (ground truth " +
        (ground_truth.empty() ? std::string("empty") : TimeRange(ground_truth, 0)) +
        ", estimate with offset " +
        (estimate.empty() ? std::string("empty") : TimeRange(estimate, offset_ns)) + ")");
  }
  MatchedTrajectories matched;
  for (const Candidate& c : kept) {
    matched.ground_truth.push_back(ground_truth[c.gt_index]);
    matched.estimate.push_back(estimate[c.est_index]);
  }
  return matched;
}

MatchedTrajectories AssociateByIndex(const Trajectory& ground_truth, const Trajectory& estimate) {
  MatchedTrajectories matched;
  size_t i = 0;
  size_t k = 0;
  while (i < ground_truth.size() && k < estimate.size()) {
    if (ground_truth[i].t_ns < estimate[k].t_ns) {
      ++i;
    } else if (estimate[k].t_ns < ground_truth[i].t_ns) {
      ++k;
    } else {
      matched.ground_truth.push_back(ground_truth[i++]);
      matched.estimate.push_back(estimate[k++]);
    }
  }
  if (matched.estimate.empty()) {
    throw DegenerateInputError("no pose numbers in common (ground truth " +
                               std::to_string(ground_truth.size()) + " poses, estimate " +
                               std::to_string(estimate.size()) + ")");
  }
  return matched;
}

const char* AlignmentModeName(AlignmentMode mode) {
  switch (mode) {
    case AlignmentMode::kNone:
      return "none";
    case AlignmentMode::kSE3:
      return "se3";
    case AlignmentMode::kSim3:
      return "sim3";
    case AlignmentMode::kPositionYaw:
      return "posyaw";
    case AlignmentMode::kOrigin:
      return "origin";
  }
  return "unknown";
}

AlignmentResult EstimateAlignment(const MatchedTrajectories& matched,
                                  const AlignmentOptions& options) {
  AlignmentResult result;
  result.mode = options.mode;
  if (options.mode == AlignmentMode::kNone) return result;
  if (options.mode == AlignmentMode::kOrigin) {
    if (matched.estimate.empty() || matched.ground_truth.empty()) {
      throw DegenerateInputError("cannot align (origin): no matched poses");
    }
    const SE3d T_gt_est =
        matched.ground_truth.front().T_world_body * matched.estimate.front().T_world_body.inverse();
    result.R_gt_est = T_gt_est.quaternion().toRotationMatrix();
    result.t_gt_est = T_gt_est.translation();
    result.num_pairs = 1;
    return result;
  }
  const size_t available = std::min(matched.ground_truth.size(), matched.estimate.size());
  const size_t n =
      options.align_first_n == 0 ? available : std::min(options.align_first_n, available);
  if (n < 3) {
    throw DegenerateInputError(std::string("cannot align (") + AlignmentModeName(options.mode) +
                               "): needs at least 3 matched poses, got " + std::to_string(n));
  }
  const Eigen::Matrix3Xd est = Positions(matched.estimate, n);
  const Eigen::Matrix3Xd gt = Positions(matched.ground_truth, n);
  const Eigen::Vector3d est_mean = est.rowwise().mean();
  const Eigen::Vector3d gt_mean = gt.rowwise().mean();
  const Eigen::Matrix3Xd est_c = est.colwise() - est_mean;
  const Eigen::Matrix3Xd gt_c = gt.colwise() - gt_mean;
  const bool yaw_only = options.mode == AlignmentMode::kPositionYaw;
  const int rows = yaw_only ? 2 : 3;
  const char* what = yaw_only ? "horizontal" : "spatial";
  RequireSpread(est_c, rows, what, "estimate");
  RequireSpread(gt_c, rows, what, "ground-truth");
  if (yaw_only) {
    FitPositionYaw(est_c, gt_c, &result);
  } else {
    FitUmeyama(est_c, gt_c, options.mode == AlignmentMode::kSim3, &result);
  }
  result.t_gt_est = gt_mean - result.scale * result.R_gt_est * est_mean;
  result.num_pairs = n;
  return result;
}

Trajectory ApplyAlignment(const AlignmentResult& alignment, const Trajectory& estimate) {
  const Eigen::Quaterniond q_gt_est(alignment.R_gt_est);
  Trajectory aligned;
  aligned.reserve(estimate.size());
  for (const StampedPose& pose : estimate) {
    const Eigen::Vector3d p =
        alignment.scale * (alignment.R_gt_est * pose.T_world_body.translation()) +
        alignment.t_gt_est;
    aligned.push_back({pose.t_ns, SE3d(q_gt_est * pose.T_world_body.quaternion(), p)});
  }
  return aligned;
}

}  // namespace perch::core
