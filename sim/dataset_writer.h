#pragma once
// Writes a simulated flight as an EuRoC/ASL dataset folder, the layout core/euroc_dataset.h
// reads:
//   <dir>/mav0/cam0/data/<t_ns>.png, cam0/data.csv ("#timestamp [ns],filename"),
//         cam0/sensor.yaml, and the same for cam1
//   <dir>/mav0/cam0/depth/<t_ns>.png   optional ground-truth disparity of cam0: uint16
//         PNG of round(disparity_px * 256), 0 where the ray misses, saturating at 65535
//         (disparity = fx * baseline / depth, the KITTI convention)
//   <dir>/mav0/imu0/data.csv ("#timestamp [ns],w_RS_S_x [rad s^-1],...,a_RS_S_z [m s^-2]"),
//         imu0/sensor.yaml
//   <dir>/mav0/state_groundtruth_estimate0/data.csv  t, p, q (w x y z), v, gyro bias,
//         accel bias, with EuRoC's column order and header
// Every file is written atomically (core/atomic_file.h); numbers in shortest round-trip
// form, so a file's bytes depend only on the values. Throws core::OutputError on failure.

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/sensor_types.h"

namespace perch::sim {

class DatasetWriter {
 public:
  // Creates the mav0 folders under `dir` (and cam0/depth when `depth` is set).
  DatasetWriter(const std::filesystem::path& dir, int png_compression, bool depth);

  const std::filesystem::path& mav0_dir() const { return mav0_dir_; }

  // PNG bytes of a CV_8UC1 image; encoding is the expensive part, and it is const and
  // independent per image, so callers may run it on other threads.
  std::vector<uint8_t> EncodeImage(const cv::Mat& image) const;
  // Disparity PNG (see above) of a CV_32FC1 depth image.
  std::vector<uint8_t> EncodeDisparity(const cv::Mat& depth, double fx_times_baseline) const;
  // mav0/camN/data/<t_ns>.png, or mav0/cam0/depth/<t_ns>.png.
  void WriteImage(int camera, int64_t t_ns, const std::vector<uint8_t>& png) const;
  void WriteDisparity(int64_t t_ns, const std::vector<uint8_t>& png) const;

  // camN/data.csv listing the images written for `stamps`; call after the images exist.
  void WriteCameraTable(int camera, const std::vector<int64_t>& stamps) const;
  void WriteCameraCalibration(int camera, const core::CameraCalibration& calibration) const;
  void WriteImu(const core::ImuCalibration& calibration,
                const std::vector<core::ImuSample>& samples) const;
  void WriteGroundTruth(const std::vector<core::GroundTruthState>& states) const;

  static std::string ImageName(int64_t t_ns) { return std::to_string(t_ns) + ".png"; }

 private:
  std::filesystem::path CameraDir(int camera) const;

  std::filesystem::path mav0_dir_;
  int png_compression_;
};

}  // namespace perch::sim
