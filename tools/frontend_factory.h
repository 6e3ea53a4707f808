#pragma once
// The frontends a pipeline config names (DESIGN.md: frontend roles): the tracker of
// run.tracker and every enabled measurement producer. A new frontend is one entry here and
// its config section in tools/pipeline_config.h.

#include <memory>
#include <vector>

#include "core/calibration.h"
#include "core/se3.h"
#include "frontend/measurement_producer.h"
#include "frontend/tracker.h"
#include "tools/pipeline_config.h"

namespace perch::tools {

struct FrontendParts {
  std::unique_ptr<frontend::Tracker> tracker;
  std::vector<std::unique_ptr<frontend::MeasurementProducer>> producers;
};

// `T_body_cam`: the rectified left camera, the frame of the dense clouds. Throws what the
// frontends' constructors throw (unusable calibrations).
FrontendParts MakeFrontends(const PipelineConfig& config, const core::StereoRigCalibration& rig,
                            const core::SE3d& T_body_cam);

}  // namespace perch::tools
