#include "core/stereo_image_loader.h"

#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/error.h"

namespace perch::core {
namespace {

cv::Mat LoadGray(const std::filesystem::path& path, const CameraCalibration& camera) {
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  if (image.empty()) throw InputError(path.string() + ": cannot read or decode image");
  if (image.cols != camera.width || image.rows != camera.height) {
    throw InputError(path.string() + ": image is " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + " px, but " + camera.name +
                     " is calibrated for " + std::to_string(camera.width) + "x" +
                     std::to_string(camera.height) + " px");
  }
  return image;
}

}  // namespace

void LoadStereoImages(const StereoFrame& frame, const StereoRigCalibration& calibration,
                      cv::Mat* left, cv::Mat* right) {
  *left = LoadGray(frame.left_path, calibration.left);
  *right = LoadGray(frame.right_path, calibration.right);
}

}  // namespace perch::core
