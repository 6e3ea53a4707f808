#include "tests/support/tiny_dataset.h"

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/calibration.h"
#include "core/sensor_yaml.h"

namespace perch::test {

void WriteTinyCalibration(const std::filesystem::path& mav0) {
  for (const std::string cam : {"cam0", "cam1"}) {
    std::filesystem::create_directories(mav0 / cam / "data");
    core::CameraCalibration camera;
    camera.name = cam;
    camera.width = 8;
    camera.height = 6;
    camera.rate_hz = 20.0;
    camera.fx = camera.fy = 5.0;
    camera.cx = 3.5;
    camera.cy = 2.5;
    camera.T_body_cam.translation().x() = cam == "cam0" ? 0.0 : 0.12;
    core::WriteCameraYaml(mav0 / cam / "sensor.yaml", camera);
  }
  std::filesystem::create_directories(mav0 / "imu0");
  core::ImuCalibration imu;
  imu.rate_hz = 200.0;
  imu.gyro_noise_density = imu.gyro_random_walk = 1e-4;
  imu.accel_noise_density = imu.accel_random_walk = 1e-3;
  core::WriteImuYaml(mav0 / "imu0" / "sensor.yaml", imu);
}

std::filesystem::path WriteTinyDataset(const std::filesystem::path& dir, int frames, int imu_rows) {
  const std::filesystem::path mav0 = dir / "mav0";
  WriteTinyCalibration(mav0);
  for (const std::string cam : {"cam0", "cam1"}) {
    std::ofstream csv(mav0 / cam / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int i = 0; i < frames; ++i) {
      const int64_t t_ns = kTinyT0Ns + i * kTinyFramePeriodNs;
      const std::string name = std::to_string(t_ns) + ".png";
      cv::imwrite((mav0 / cam / "data" / name).string(), cv::Mat(6, 8, CV_8UC1, cv::Scalar(0)));
      csv << t_ns << "," << name << "\n";
    }
  }
  std::ofstream csv(mav0 / "imu0" / "data.csv");
  for (int i = 0; i < imu_rows; ++i) csv << kTinyT0Ns + i * kTinyImuPeriodNs << ",0,0,0,0,0,9.81\n";
  return mav0;
}

}  // namespace perch::test
