#include "factors/reprojection_factor.h"

namespace perch::factors {

ReprojectionCamera::ReprojectionCamera(const core::CameraModel& camera,
                                       const core::SE3d& T_body_cam)
    : model(camera.distortion_model()), intrinsics(camera.intrinsics()), max_r2(camera.max_r2()) {
  const core::SE3d T_cam_body = T_body_cam.inverse();
  R_cam_body = T_cam_body.rotationMatrix();
  p_cam_body = T_cam_body.translation();
}

}  // namespace perch::factors
