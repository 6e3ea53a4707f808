#pragma once
// When the renders of one motion-blurred image are taken (SensorConfig::exposure_time_s).

#include <cstdint>
#include <vector>

#include "core/camera_model.h"
#include "core/se3.h"
#include "sim/terrain.h"
#include "sim/trajectory.h"

namespace perch::sim {

// Flight times of the renders of the image captured at t_ns: the exposure
// [t - exposure / 2, t + exposure / 2] cut into n equal parts, one render at the centre of
// each. n is odd (so the middle render is at t itself) and the smallest that keeps the image
// motion between neighbouring renders within 1 px, capped at max_samples. The motion is the
// largest displacement over the exposure of the ground points seen at the image's corners
// and centre, with the ground taken as level at the terrain height under the camera (closer
// obstacles move faster, and get slightly coarser steps). An exposure of 0 gives {t_ns}.
std::vector<int64_t> ExposureTimes(const FlightTrajectory& trajectory, const Heightfield& terrain,
                                   const core::CameraModel& camera, const core::SE3d& T_body_cam,
                                   int64_t t_ns, double exposure_time_s, int max_samples);

}  // namespace perch::sim
