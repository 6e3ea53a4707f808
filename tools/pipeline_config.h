#pragma once
// The config of `perch run`: one YAML file with a section per part of the pipeline.
//
//   run:       how the flight is replayed (this header)
//   frontend:  the visual frontend (frontend/visual/visual_frontend_config.h)
//   backend:   factors, window, solver, batch smoothing, health, initialization
//              (backend/backend_config.h)
//
// Shipped pipelines: configs/vo.yaml, vio.yaml, imu_only.yaml and the *_batch variants.

#include "backend/backend_config.h"
#include "core/config.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::tools {

struct RunConfig {
  // Integrate the gyro between frames as the frontend's rotation prior (needs an IMU).
  bool gyro_rotation_prior = true;

  template <class V>
  void Visit(V& v) {
    v("gyro_rotation_prior", gyro_rotation_prior);
  }
  void Validate() const {}
};

struct PipelineConfig {
  RunConfig run;
  frontend::VisualFrontendConfig frontend;
  backend::BackendConfig backend;

  template <class V>
  void Visit(V& v) {
    v("run", run);
    v("frontend", frontend);
    v("backend", backend);
  }
  void Validate() const {
    core::ValidateSection("run", run);
    core::ValidateSection("frontend", frontend);
    core::ValidateSection("backend", backend);
  }
  bool uses_imu() const { return backend.factors.imu.enabled || run.gyro_rotation_prior; }
};

}  // namespace perch::tools
