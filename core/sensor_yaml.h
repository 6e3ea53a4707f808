#pragma once
// EuRoC/ASL `sensor.yaml` files (cam0, cam1, imu0), read into calibration.h structs and
// written in the same layout (the simulator writes its rig this way, so a simulated flight
// is an ordinary EuRoC dataset). The files start with the OpenCV-style `%YAML:1.0`
// directive, which yaml-cpp accepts.
//
// Readers throw InputError "file:line:column: key: message" (1-based line and column of
// the offending node, or of the enclosing map for a missing key). Keys perch does not use
// (`comment`, extra fields) are ignored, since EuRoC files carry several.

#include <filesystem>
#include <string>

#include "core/calibration.h"

namespace perch::core {

// Largest |R^T R - I| entry accepted in a T_BS rotation block. EuRoC prints 12 digits, so
// real calibrations are orthonormal to ~1e-10; 1e-6 still rejects a mistyped entry.
constexpr double kRigidTransformTolerance = 1e-6;

// Camera: T_BS, rate_hz, resolution [w, h], camera_model (pinhole), intrinsics
// [fu, fv, cu, cv], distortion_model (radial-tangential | radtan | equidistant | equi |
// fisheye | none) and 4 distortion_coefficients. `name` is stored as the camera's name.
CameraCalibration ReadCameraYaml(const std::filesystem::path& path, const std::string& name);

// IMU: T_BS, rate_hz and the four continuous-time noise parameters.
ImuCalibration ReadImuYaml(const std::filesystem::path& path);

// Write atomically (core/atomic_file.h) with numbers in shortest round-trip form, so the
// readers return the same values (the rotation up to rounding of quaternion <-> matrix).
// Throw OutputError when the file cannot be written.
void WriteCameraYaml(const std::filesystem::path& path, const CameraCalibration& camera);
void WriteImuYaml(const std::filesystem::path& path, const ImuCalibration& imu);

}  // namespace perch::core
