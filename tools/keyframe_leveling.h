#pragma once
// Leveling of past keyframes (run.level_past_keyframes): a keyframe leaves the sliding
// window with the gravity direction known then, and the tilt the window learns later
// (accelerometer bias and tilt separate only when the heading changes) is applied back to
// it, as a smoother would. The window's only absolute position is the first
// visual-inertial keyframe's prior, carried on by the marginalization priors, so when a
// turn reveals the tilt the window's world turns about that keyframe (docs/vio.md,
// section 4a: measurements). Each keyframe that left the window turns the same way: by
// the tilt change of its anchor (the oldest keyframe left after it) since it left, about
// that pivot, composed with the anchor's own leveling. Heading and position changes are
// not propagated: they come from loop closures, which a rigid move of the past would get
// wrong.

#include <cstdint>
#include <map>

#include "core/se3.h"

namespace perch::tools {

struct LevelingAnchor {
  int64_t t_ns = 0;         // the anchor keyframe
  core::SE3d T_world_body;  // its estimate when the keyframe left the window
};

// The correction of each keyframe's final window estimate (applied on the left), from
// the newest back; keyframes without an anchor whose leveling is known take their newer
// neighbour's (identity for the newest).
std::map<int64_t, core::SE3d> LevelingCorrections(const std::map<int64_t, core::SE3d>& window_poses,
                                                  const std::map<int64_t, LevelingAnchor>& anchors,
                                                  const Eigen::Vector3d& pivot);

}  // namespace perch::tools
