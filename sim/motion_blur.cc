#include "sim/motion_blur.h"

#include <algorithm>
#include <cmath>

#include "core/time.h"

namespace perch::sim {
namespace {

// Image displacement [px] over the exposure of the level-ground points seen at the corners
// and centre of the image at its middle.
double ImageMotionPx(const FlightTrajectory& trajectory, const Heightfield& terrain,
                     const core::CameraModel& camera, const core::SE3d& T_body_cam, int64_t t_ns,
                     int64_t half_exposure_ns) {
  const core::SE3d T_world_cam = trajectory.At(t_ns).T_world_body() * T_body_cam;
  const core::SE3d T_cam_world_begin =
      (trajectory.At(t_ns - half_exposure_ns).T_world_body() * T_body_cam).inverse();
  const core::SE3d T_cam_world_end =
      (trajectory.At(t_ns + half_exposure_ns).T_world_body() * T_body_cam).inverse();
  const Eigen::Vector3d& center = T_world_cam.translation();
  const double ground_z =
      terrain.Contains(center.x(), center.y()) ? terrain.Height(center.x(), center.y()) : 0.0;
  const double w = camera.width() - 1.0, h = camera.height() - 1.0;
  double motion_px = 0.0;
  for (const Eigen::Vector2d& uv :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(w, 0), Eigen::Vector2d(0, h), Eigen::Vector2d(w, h),
        Eigen::Vector2d(0.5 * w, 0.5 * h)}) {
    const Eigen::Vector3d ray = T_world_cam.quaternion() * camera.Unproject(uv);
    if (ray.z() >= -1e-6 || center.z() <= ground_z) continue;  // sees no ground below
    const Eigen::Vector3d p_world = center + (ground_z - center.z()) / ray.z() * ray;
    Eigen::Vector2d begin, end;
    if (camera.Project(T_cam_world_begin * p_world, &begin) &&
        camera.Project(T_cam_world_end * p_world, &end)) {
      motion_px = std::max(motion_px, (end - begin).norm());
    }
  }
  return motion_px;
}

}  // namespace

std::vector<int64_t> ExposureTimes(const FlightTrajectory& trajectory, const Heightfield& terrain,
                                   const core::CameraModel& camera, const core::SE3d& T_body_cam,
                                   int64_t t_ns, double exposure_time_s, int max_samples) {
  if (exposure_time_s <= 0.0) return {t_ns};
  const double exposure_ns = 1e9 * exposure_time_s;
  const double motion_px =
      ImageMotionPx(trajectory, terrain, camera, T_body_cam, t_ns, std::llround(0.5 * exposure_ns));
  // Renders motion / n px apart: n >= motion, rounded up to odd.
  int count = std::max(1, static_cast<int>(std::ceil(motion_px)));
  if (count % 2 == 0) ++count;
  count = std::min(count, max_samples);
  std::vector<int64_t> times;
  for (int k = 0; k < count; ++k) {
    times.push_back(t_ns + std::llround(exposure_ns * ((k + 0.5) / count - 0.5)));
  }
  return times;
}

}  // namespace perch::sim
