#pragma once
// The IMU residual of a real flight, and its replay onto simulated readings.
//
// The residual is what the IMU measured minus what the ground-truth motion and biases
// imply, per sample k and in the IMU (= body) frame:
//   r_gyro,k  = gyro_k  - omega_body(t_k) - b_g(t_k)
//   r_accel,k = accel_k - R(t_k)^T (a_world(t_k) - g_world) - b_a(t_k),  g_world = (0, 0,
//   -kGravity)
// It holds everything a simulator's white-noise model leaves out: rotor vibration, the real
// sensor noise, scale and axis errors, and the ground truth's own error.
//
// The motion: least-squares uniform quintic B-splines with knots knot_spacing_s apart are
// fitted to the ground-truth positions and to its quaternions (signs made continuous), with
// a small penalty on second differences of the control points so that every control point
// is determined. Differentiating gives a_world; with q' = q / |q| (the fitted quaternion is
// only nearly unit), R = R(q') and omega_body = 2 vec(conj(q') dq'/dt). The biases are the
// ground truth's, interpolated linearly. The fit is a low-pass filter: motion faster than
// about 1 / (2 knot_spacing_s) Hz is not followed and stays in the residual (at EuRoC's
// 20 Hz ground truth and 0.1 s knots, 5 Hz). Samples within 3 knot spacings of either end
// of the ground truth are left out, where the fit is poorly constrained.
//
// File: a CSV in imu0/data.csv's layout (t_ns, gyro xyz [rad/s], accel xyz [m/s^2]) with the
// residual in place of the readings; stamps are those of the source IMU.

#include <cstddef>
#include <filesystem>
#include <vector>

#include "core/sensor_types.h"

namespace perch::sim {

struct ImuResidualOptions {
  double knot_spacing_s = 0.1;
};

// The residual at every IMU sample inside the ground truth's span, less the margins.
// `truth` must be sorted, with rotations, velocities and biases (EuRoC's
// state_groundtruth_estimate0), on the IMU's clock. Throws core::DegenerateInputError when
// it lacks rotations or biases, covers less than 8 knot spacings or fewer than 2 samples are
// left, or for a knot spacing that is not positive.
std::vector<core::ImuSample> ComputeImuResidual(const std::vector<core::ImuSample>& imu,
                                                const std::vector<core::GroundTruthState>& truth,
                                                const ImuResidualOptions& options = {});

// The same from an EuRoC/ASL dataset: `dir` is the folder holding mav0, or mav0 itself, with
// imu0/data.csv and state_groundtruth_estimate0/data.csv. Any rejected row is an error.
// Throws core::InputError for missing or bad files.
std::vector<core::ImuSample> ComputeEurocImuResidual(const std::filesystem::path& dir,
                                                     const ImuResidualOptions& options = {});

// Writes / reads the residual CSV (see above). Write throws core::OutputError; read throws
// core::InputError for a missing file, any bad row, or fewer than 2 rows.
void WriteImuResidual(const std::filesystem::path& csv,
                      const std::vector<core::ImuSample>& residual);
std::vector<core::ImuSample> ReadImuResidual(const std::filesystem::path& csv);

// A residual CSV, or an EuRoC dataset folder whose residual ComputeEurocImuResidual
// computes with the default options. Throws core::InputError naming `path` when it is
// neither.
std::vector<core::ImuSample> LoadImuResidual(const std::filesystem::path& path);

// Adds residual[(first + k) mod residual.size()] to samples[k], gyro and accel: the
// residual is replayed sample by sample, cycling. `residual` must not be empty.
void AddImuResidual(const std::vector<core::ImuSample>& residual, size_t first,
                    std::vector<core::ImuSample>* samples);

}  // namespace perch::sim
