#include "tools/frontend_factory.h"

#include "core/error.h"
#include "frontend/icp/icp_producer.h"
#include "frontend/visual/visual_frontend.h"

namespace perch::tools {

FrontendParts MakeFrontends(const PipelineConfig& config, const core::StereoRigCalibration& rig,
                            const core::SE3d& T_body_cam) {
  FrontendParts parts;
  // run.tracker is validated against these names (tools/pipeline_config.h).
  if (config.run.tracker == "visual") {
    parts.tracker = std::make_unique<frontend::VisualFrontend>(config.frontend, rig);
  } else {
    throw core::ConfigError("run.tracker: unknown tracker '" + config.run.tracker + "'");
  }
  if (config.icp.enabled) {
    parts.producers.push_back(std::make_unique<frontend::IcpProducer>(config.icp, T_body_cam));
  }
  return parts;
}

}  // namespace perch::tools
