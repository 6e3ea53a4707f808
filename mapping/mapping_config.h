#pragma once
// The `mapping` section of a pipeline config (tools/pipeline_config.h): dense stereo per
// keyframe and the voxel map its clouds are fused into. The registration of keyframe
// clouds is the ICP frontend's (frontend/icp/icp_frontend.h), and the elevation grid of
// the landing evaluation covers the fused map (landing::CloudLandingConfig).

#include "core/config.h"
#include "mapping/dense_stereo.h"
#include "mapping/voxel_map.h"

namespace perch::mapping {

// Pipelines look down at textured ground from a few metres. There block matching is
// about twice as accurate as SGBM, whose smoothness terms spread and lock its sub-pixel
// errors. Its parabola sub-pixel fit still locks disparities to preferred fractions, so
// the points are re-fitted at full resolution on 21x21 windows, and the residual gate
// drops ground whose windows misfit (plants, which the windows would smooth flat; landing
// counts them against their cells, landing.max_rejected_fraction). SGBM stays the default
// of DenseStereoConfig: it wins on general scenes with large disparity ranges
// (Middlebury). docs/mapping.md: dense stereo measurements.
inline DenseStereoConfig GroundStereoDefaults() {
  DenseStereoConfig config;
  config.method = StereoMethod::kBlockMatching;
  config.block_size = 9;
  config.pixel_stride = 3;     // every 6th input pixel each way: the refinement windows overlap
  config.refine_half_px = 10;  // 21x21: larger windows fit more precisely
  config.max_residual_ratio = 1.6;  // catches the plants the 21x21 windows smooth flat
  config.residual_half_window = 6;  // 13x13 samples: about 85 cm from 5 m
  return config;
}

struct MappingConfig {
  DenseStereoConfig dense_stereo = GroundStereoDefaults();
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
