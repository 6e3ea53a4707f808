#pragma once
// Image loading for stereo frames, kept apart from euroc_dataset.h so that code which
// only streams or indexes a dataset does not pull in OpenCV.

#include <opencv2/core.hpp>

#include "core/calibration.h"
#include "core/sensor_types.h"

namespace perch::core {

// Reads both images as 8-bit grayscale. Throws InputError naming the file when an image
// cannot be read or decoded, or when its size differs from the camera's calibrated
// resolution (a calibration for another sensor mode would be silently wrong).
void LoadStereoImages(const StereoFrame& frame, const StereoRigCalibration& calibration,
                      cv::Mat* left, cv::Mat* right);

}  // namespace perch::core
