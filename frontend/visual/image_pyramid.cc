#include "frontend/visual/image_pyramid.h"

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace perch::frontend {

ImagePyramid BuildPyramid(const cv::Mat& image, int levels) {
  if (image.type() != CV_8UC1)
    throw core::InputError("image pyramid: expected an 8-bit grey image");
  ImagePyramid pyramid(static_cast<size_t>(levels));
  pyramid[0] = image;
  for (int level = 1; level < levels; ++level) {
    const cv::Mat& finer = pyramid[level - 1];
    // INTER_AREA with an exact factor of 2 is the 2x2 block mean.
    cv::resize(finer(cv::Rect(0, 0, finer.cols / 2 * 2, finer.rows / 2 * 2)), pyramid[level],
               cv::Size(finer.cols / 2, finer.rows / 2), 0.0, 0.0, cv::INTER_AREA);
  }
  return pyramid;
}

}  // namespace perch::frontend
