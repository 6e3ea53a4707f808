#pragma once
// The stereo payload of a FrameInput (frontend/tracker.h) for image frontends.

#include <opencv2/core.hpp>

namespace perch::frontend {

// The frontend copies what it keeps, so the caller may reuse the buffers after ProcessFrame.
struct StereoImages {
  cv::Mat left;   // 8-bit grey (CV_8UC1)
  cv::Mat right;  // 8-bit grey, same size
  // False: raw camera images, which the frontend rectifies with the rig calibration it was
  // built from. True: already rectified (core::StereoRectifier::Rectify, or a synthetic
  // ideal pinhole pair).
  bool rectified = false;
};

}  // namespace perch::frontend
