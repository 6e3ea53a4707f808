#pragma once
// The `mapping` section of a pipeline config (tools/pipeline_config.h): dense stereo per
// keyframe and the voxel map its clouds are fused into. The registration of keyframe
// clouds is the ICP frontend's (frontend/icp/icp_frontend.h), and the elevation grid of
// the landing evaluation covers the fused map (landing::CloudLandingConfig).

#include "core/config.h"
#include "mapping/dense_stereo.h"
#include "mapping/voxel_map.h"

namespace perch::mapping {

struct MappingConfig {
  DenseStereoConfig dense_stereo;
  VoxelMapConfig voxel_map;

  template <class V>
  void Visit(V& v) {
    v("dense_stereo", dense_stereo);
    v("voxel_map", voxel_map);
  }
  void Validate() const {
    core::ValidateSection("dense_stereo", dense_stereo);
    core::ValidateSection("voxel_map", voxel_map);
  }
};

}  // namespace perch::mapping
