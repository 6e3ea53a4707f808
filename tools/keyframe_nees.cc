#include "tools/keyframe_nees.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/lie.h"
#include "factors/noise_model.h"
#include "tools/text_table.h"

namespace perch::tools {
namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

struct TruthAt {
  core::SE3d T_world_body;
  Eigen::Vector3d v_world;
};

std::optional<TruthAt> Interpolate(const std::vector<core::GroundTruthState>& truth, int64_t t_ns,
                                   int64_t max_gap_ns) {
  const auto after =
      std::lower_bound(truth.begin(), truth.end(), t_ns,
                       [](const core::GroundTruthState& row, int64_t t) { return row.t_ns < t; });
  if (after == truth.end()) return std::nullopt;
  if (after->t_ns == t_ns) return TruthAt{after->T_world_body, after->v_world};
  if (after == truth.begin() || after->t_ns - t_ns > max_gap_ns) return std::nullopt;
  const auto before = std::prev(after);
  if (t_ns - before->t_ns > max_gap_ns) return std::nullopt;
  const double alpha =
      static_cast<double>(t_ns - before->t_ns) / static_cast<double>(after->t_ns - before->t_ns);
  return TruthAt{core::InterpolatePose(before->t_ns, before->T_world_body, after->t_ns,
                                       after->T_world_body, t_ns),
                 (1.0 - alpha) * before->v_world + alpha * after->v_world};
}

// The transform taking the truth's world into the estimate's at one keyframe.
core::SE3d TieWorlds(const core::SE3d& T_est, const core::SE3d& T_true, bool gravity_aligned) {
  const Eigen::Matrix3d R_delta =
      T_est.quaternion().toRotationMatrix() * T_true.quaternion().toRotationMatrix().transpose();
  Eigen::Quaterniond q(R_delta);
  if (gravity_aligned) {
    const double yaw = std::atan2(R_delta(1, 0) - R_delta(0, 1), R_delta(0, 0) + R_delta(1, 1));
    q = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  }
  return core::SE3d(q, T_est.translation() - q * T_true.translation());
}

}  // namespace

std::vector<KeyframeNees> KeyframeNeesAgainstTruth(
    const std::map<int64_t, backend::KeyframeState>& states,
    const std::map<int64_t, factors::Matrix9d>& covariances,
    const std::vector<core::GroundTruthState>& truth, const NeesOptions& options) {
  if (!truth.empty() && !truth.front().has_rotation) {
    throw core::InputError("the ground truth has no orientations: no pose NEES");
  }
  std::vector<KeyframeNees> result;
  std::optional<core::SE3d> T_est_true;
  for (const auto& [t_ns, covariance] : covariances) {
    const auto state = states.find(t_ns);
    if (t_ns < options.first_t_ns || state == states.end()) continue;
    const int64_t t_imu_ns = t_ns - options.time_offset_ns;
    const std::optional<TruthAt> at = Interpolate(truth, t_imu_ns, options.max_truth_gap_ns);
    if (!at) continue;
    const bool has_velocity = std::isfinite(covariance(8, 8));
    if (has_velocity && !truth.front().has_velocity_and_biases) {
      throw core::InputError("the ground truth has no velocities: no velocity NEES");
    }
    const core::SE3d T_est = state->second.T_world_body();
    if (!T_est_true) {  // the tie keyframe holds the gauge: its NEES says nothing
      T_est_true = TieWorlds(T_est, at->T_world_body, options.gravity_aligned);
      continue;
    }
    const core::SE3d T_true = *T_est_true * at->T_world_body;
    Eigen::Matrix<double, 9, 1> error;
    error.head<3>() = T_est.translation() - T_true.translation();
    error.segment<3>(3) = core::LogSO3(T_est.quaternion() * T_true.quaternion().conjugate());
    error.tail<3>() = state->second.v_world() - T_est_true->quaternion() * at->v_world;

    KeyframeNees n;
    n.t_ns = t_imu_ns;
    n.pose = factors::MahalanobisSquared(covariance.topLeftCorner<6, 6>(), error.head<6>());
    n.position = factors::MahalanobisSquared(covariance.topLeftCorner<3, 3>(), error.head<3>());
    n.rotation = factors::MahalanobisSquared(covariance.block<3, 3>(3, 3), error.segment<3>(3));
    n.velocity = has_velocity ? factors::MahalanobisSquared(covariance.bottomRightCorner<3, 3>(),
                                                            error.tail<3>())
                              : std::numeric_limits<double>::quiet_NaN();
    n.position_error_m = error.head<3>().norm();
    n.rotation_error_deg = error.segment<3>(3).norm() * kDegPerRad;
    n.tilt_error_deg = error.segment<2>(3).norm() * kDegPerRad;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> tilt(covariance.block<2, 2>(3, 3));
    n.tilt_sigma_deg = std::sqrt(std::max(0.0, tilt.eigenvalues()(1))) * kDegPerRad;
    result.push_back(n);
  }
  return result;
}

std::string KeyframeNeesCsv(const std::vector<KeyframeNees>& nees) {
  std::ostringstream out;
  out << "#timestamp [ns],nees_pose,nees_position,nees_rotation,nees_velocity,"
         "position_error_m,rotation_error_deg,tilt_error_deg,tilt_sigma_deg\n";
  for (const KeyframeNees& n : nees) {
    out << n.t_ns << ',' << Fixed(n.pose, 4) << ',' << Fixed(n.position, 4) << ','
        << Fixed(n.rotation, 4) << ',' << Fixed(n.velocity, 4) << ','
        << Fixed(n.position_error_m, 6) << ',' << Fixed(n.rotation_error_deg, 5) << ','
        << Fixed(n.tilt_error_deg, 5) << ',' << Fixed(n.tilt_sigma_deg, 5) << '\n';
  }
  return out.str();
}

std::string KeyframeCovariancesCsv(const std::map<int64_t, factors::Matrix9d>& covariances,
                                   int64_t time_offset_ns) {
  static const char* kAxes[] = {"px", "py", "pz", "rx", "ry", "rz", "vx", "vy", "vz"};
  std::ostringstream out;
  out << "#timestamp [ns]";
  for (int i = 0; i < 9; ++i) {
    for (int j = i; j < 9; ++j) out << ",c_" << kAxes[i] << '_' << kAxes[j];
  }
  out << '\n';
  char value[32];
  for (const auto& [t_ns, covariance] : covariances) {
    out << t_ns - time_offset_ns;
    for (int i = 0; i < 9; ++i) {
      for (int j = i; j < 9; ++j) {
        std::snprintf(value, sizeof(value), ",%.9g", covariance(i, j));
        out << value;
      }
    }
    out << '\n';
  }
  return out.str();
}

NeesSummary SummarizeNees(const std::vector<KeyframeNees>& nees) {
  NeesSummary summary;
  summary.keyframes = nees.size();
  if (nees.empty()) return summary;
  for (const KeyframeNees& n : nees) {
    summary.mean_pose += n.pose;
    summary.mean_position += n.position;
    summary.mean_rotation += n.rotation;
    summary.mean_velocity += n.velocity;
  }
  const double count = static_cast<double>(nees.size());
  summary.mean_pose /= count;
  summary.mean_position /= count;
  summary.mean_rotation /= count;
  summary.mean_velocity /= count;
  return summary;
}

}  // namespace perch::tools
