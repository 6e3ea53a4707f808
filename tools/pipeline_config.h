#pragma once
// The config of `perch run`: one YAML file with a section per part of the pipeline.
//
//   run:       how the flight is replayed (this header)
//   frontend:  the visual frontend (frontend/visual/visual_frontend_config.h)
//   icp:       ICP relative poses between keyframe clouds (frontend/icp/icp_frontend.h)
//   mapping:   dense stereo per keyframe, fused voxel map (mapping/mapping_config.h)
//   landing:   elevation grid and landing evaluation of the map (landing/landing_map.h,
//              the format of `perch landing --config`)
//   backend:   factors, window, solver, batch smoothing, health, initialization
//              (backend/backend_config.h)
//
// Shipped pipelines: configs/vo.yaml, vio.yaml, vio_icp.yaml, imu_only.yaml and the
// *_batch variants.

#include "backend/backend_config.h"
#include "core/config.h"
#include "frontend/icp/icp_frontend.h"
#include "frontend/visual/visual_frontend_config.h"
#include "landing/landing_map.h"
#include "mapping/mapping_config.h"

namespace perch::tools {

struct RunConfig {
  // The per-frame tracker (tools/frontend_factory.h): "visual", the semi-direct stereo
  // frontend configured by the `frontend` section.
  std::string tracker = "visual";
  // Integrate the gyro between frames as the frontend's rotation prior (needs an IMU).
  bool gyro_rotation_prior = true;
  // Dense stereo per keyframe, fused with the final poses into a map that is evaluated
  // for landing at the end of the flight.
  bool build_map = true;
  // Frames the frontend tracks while a keyframe's dense stereo, ICP and window update run
  // on a second thread; their result reaches the frontend before the frame after these
  // (or before the next keyframe, if sooner). 0: all on one thread, the frontend waiting
  // for each update. Results do not depend on thread timing, only on this number.
  int backend_lag_frames = 3;
  // IMU pipelines: a keyframe leaves the window with the gravity direction known then; the
  // tilt the window learns later (accelerometer bias and tilt separate only when the
  // heading changes) is applied back to it at the end, as a smoother would
  // (Pipeline::LevelPastKeyframes). Keyframe outputs and the map use it; the frames and
  // the NEES keep the online estimates.
  bool level_past_keyframes = true;
  // Write the keyframe measurement stream to RUN_DIR/measurements/ for `perch smooth`
  // (tools/recorded_measurements.h); keeps every keyframe's input in memory until the end.
  bool record_measurements = false;

  template <class V>
  void Visit(V& v) {
    v("tracker", tracker);
    v("gyro_rotation_prior", gyro_rotation_prior);
    v("build_map", build_map);
    v("backend_lag_frames", backend_lag_frames);
    v("level_past_keyframes", level_past_keyframes);
    v("record_measurements", record_measurements);
  }
  void Validate() const {
    core::RequireConfig(tracker == "visual", "tracker",
                        "unknown tracker '" + tracker + "' (known: visual)");
    core::RequireConfig(backend_lag_frames >= 0, "backend_lag_frames",
                        "must be 0 or more (got " + std::to_string(backend_lag_frames) + ")");
  }
};

struct PipelineConfig {
  RunConfig run;
  frontend::VisualFrontendConfig frontend;
  frontend::IcpConfig icp;
  mapping::MappingConfig mapping;
  landing::CloudLandingConfig landing;
  backend::BackendConfig backend;

  template <class V>
  void Visit(V& v) {
    v("run", run);
    v("frontend", frontend);
    v("icp", icp);
    v("mapping", mapping);
    v("landing", landing);
    v("backend", backend);
  }
  void Validate() const {
    core::ValidateSection("run", run);
    core::ValidateSection("frontend", frontend);
    core::ValidateSection("icp", icp);
    core::ValidateSection("mapping", mapping);
    core::ValidateSection("landing", landing);
    core::ValidateSection("backend", backend);
    // Measurements the backend would drop are a config mistake, not an ablation.
    core::RequireConfig(!icp.enabled || backend.factors.icp.enabled, "icp.enabled",
                        "needs backend.factors.icp.enabled: true");
  }
  bool uses_imu() const { return backend.factors.imu.enabled || run.gyro_rotation_prior; }
};

}  // namespace perch::tools
