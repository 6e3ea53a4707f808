#pragma once
// A trajectory is a time-ordered list of body poses in one world frame. Readers and the
// evaluation keep whether the file had real timestamps (KITTI files do not: their poses
// are numbered by row, and t_ns holds that row number).

#include <cstdint>
#include <vector>

#include "core/se3.h"

namespace perch::core {

struct StampedPose {
  int64_t t_ns = 0;
  SE3d T_world_body;
};

using Trajectory = std::vector<StampedPose>;

}  // namespace perch::core
