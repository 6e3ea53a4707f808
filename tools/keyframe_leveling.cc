#include "tools/keyframe_leveling.h"

namespace perch::tools {

std::map<int64_t, core::SE3d> LevelingCorrections(const std::map<int64_t, core::SE3d>& window_poses,
                                                  const std::map<int64_t, LevelingAnchor>& anchors,
                                                  const Eigen::Vector3d& pivot) {
  std::map<int64_t, core::SE3d> leveling;
  core::SE3d newer;
  for (auto it = window_poses.rbegin(); it != window_poses.rend(); ++it) {
    const auto anchor = anchors.find(it->first);
    const auto anchor_leveling =
        anchor == anchors.end() ? leveling.end() : leveling.find(anchor->second.t_ns);
    if (anchor_leveling != leveling.end()) {
      const core::SE3d& then = anchor->second.T_world_body;
      const core::SE3d& now = window_poses.at(anchor->second.t_ns);
      const Eigen::Quaterniond change = now.quaternion() * then.quaternion().conjugate();
      const Eigen::Quaterniond tilt = Eigen::Quaterniond::FromTwoVectors(
          Eigen::Vector3d::UnitZ(), change * Eigen::Vector3d::UnitZ());
      newer = anchor_leveling->second * core::SE3d(tilt, pivot - tilt * pivot);
    }
    leveling[it->first] = newer;
  }
  return leveling;
}

}  // namespace perch::tools
