#include "frontend/icp/icp_producer.h"

#include <cstring>
#include <utility>

#include "core/csv_format.h"
#include "core/error.h"
#include "core/stopwatch.h"

namespace perch::frontend {

using core::MsSince;

IcpProducer::IcpProducer(const IcpConfig& config, const core::SE3d& T_body_cam)
    : icp_(config, T_body_cam), T_body_cam_(T_body_cam) {}

std::string IcpProducer::log_header() const {
  return "#timestamp [ns],kind,target_timestamp [ns],outcome,iterations,source_points,"
         "target_points,inliers,photometric_inliers,inlier_fraction,rms_residual_m,"
         "rms_intensity,rank,"
         "constrained_axes,correction_m,correction_deg,icp_ms,tx,ty,tz,qx,qy,qz,qw,failure";
}

void IcpProducer::Record(int64_t t_ns, const char* kind, IcpResult icp, double ms,
                         ProducedMeasurements* out) const {
  using core::FixedDecimals;
  const mapping::RegistrationResult& r = icp.registration;
  const core::SE3d T_target_source_body = T_body_cam_ * r.T_target_source * T_body_cam_.inverse();
  out->log_rows.push_back(
      std::to_string(t_ns) + ',' + kind + ',' + std::to_string(icp.t_target_ns) + ',' +
      IcpOutcomeName(icp.outcome) + ',' + std::to_string(r.iterations) + ',' +
      std::to_string(r.num_source_points) + ',' + std::to_string(r.num_target_points) + ',' +
      std::to_string(r.num_inliers) + ',' + std::to_string(r.num_photometric) + ',' +
      FixedDecimals(r.inlier_fraction, 3) + ',' + FixedDecimals(r.rms_residual_m, 4) + ',' +
      FixedDecimals(r.rms_intensity, 2) + ',' + std::to_string(r.degeneracy.rank) + ',' +
      r.degeneracy.ConstrainedAxes() + ',' + FixedDecimals(icp.correction_m, 4) + ',' +
      FixedDecimals(icp.correction_deg, 3) + ',' + FixedDecimals(ms, 2) + ',' +
      core::PoseCsv(T_target_source_body) + ",\"" + r.failure + "\"");
  out->outcomes.push_back(std::string(std::strcmp(kind, "loop") == 0 ? "loop_" : "") +
                          IcpOutcomeName(icp.outcome));
  if (icp.measurement) out->relative_poses.push_back(std::move(*icp.measurement));
}

ProducedMeasurements IcpProducer::Produce(const KeyframeData& keyframe) {
  if (keyframe.cloud_cam == nullptr || keyframe.T_world_body == nullptr) {
    throw core::InputError("icp: keyframe " + std::to_string(keyframe.t_ns) +
                           " has no dense cloud or no pose estimates");
  }
  static const mapping::Intensities kNoIntensities;
  const mapping::Intensities& intensities =
      keyframe.intensity_cam ? *keyframe.intensity_cam : kNoIntensities;
  ProducedMeasurements out;
  auto start = core::SteadyClock::now();
  IcpResult icp =
      icp_.ProcessKeyframe(keyframe.t_ns, *keyframe.cloud_cam, *keyframe.T_world_body, intensities);
  double ms = MsSince(start);
  out.timings.push_back({"", ms});
  Record(keyframe.t_ns, "sequential", std::move(icp), ms, &out);
  if (!icp_.closes_loops()) return out;
  start = core::SteadyClock::now();
  icp = icp_.CloseLoop(keyframe.t_ns, *keyframe.T_world_body);
  ms = MsSince(start);
  out.timings.push_back({"loop closure", ms});
  if (icp.outcome != IcpOutcome::kNoTarget) Record(keyframe.t_ns, "loop", std::move(icp), ms, &out);
  return out;
}

}  // namespace perch::frontend
