#pragma once
// The ICP frontend (frontend/icp/icp_frontend.h) as a measurement producer: each keyframe's
// dense cloud is aligned to the previous keyframes' clouds and, with loop closures on, to
// an archived keyframe's on revisits; accepted alignments become relative-pose
// measurements. Its log (icp.csv) has one row per alignment: kind (sequential, loop),
// target keyframe, outcome, the registration's result and failure, the correction from the
// estimate, the time and the resulting body relative pose (target to source keyframe).

#include <cstdint>
#include <string>

#include "core/se3.h"
#include "frontend/icp/icp_frontend.h"
#include "frontend/measurement_producer.h"

namespace perch::frontend {

class IcpProducer final : public MeasurementProducer {
 public:
  // `config` must be Validate()d; T_body_cam is the frame of the clouds.
  IcpProducer(const IcpConfig& config, const core::SE3d& T_body_cam);

  std::string name() const override { return "icp"; }
  bool needs_dense_cloud() const override { return true; }
  std::string log_header() const override;
  // Throws core::InputError without a dense cloud.
  ProducedMeasurements Produce(const KeyframeData& keyframe) override;
  void KeyframeRejected(int64_t t_ns) override { icp_.RemoveKeyframe(t_ns); }
  void KeyframeFinal(int64_t t_ns, const core::SE3d& T_world_body) override {
    icp_.SetFinalPose(t_ns, T_world_body);
  }

 private:
  // Logs one alignment and keeps its measurement.
  void Record(int64_t t_ns, const char* kind, IcpResult icp, double ms,
              ProducedMeasurements* out) const;

  IcpFrontend icp_;
  core::SE3d T_body_cam_;
};

}  // namespace perch::frontend
