#include "backend/pose_constraints.h"

#include "backend/relative_pose_factors.h"

namespace perch::backend {

const std::vector<PoseConstraintKind>& PoseConstraintKinds() {
  static const std::vector<PoseConstraintKind> kinds = {
      {MakeRelativePoseFactors, EncodeRelativePoses, DecodeRelativePoses},
  };
  return kinds;
}

}  // namespace perch::backend
