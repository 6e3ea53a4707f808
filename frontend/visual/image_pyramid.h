#pragma once
// Image pyramids by 2x2 averaging, and the pixel maps between their levels.
//
// Averaging 2x2 blocks puts the centre of level-L pixel i at level-0 coordinate
// (i + 0.5) 2^L - 0.5 (pixel centres at integers, as everywhere in perch), so a level-0
// pixel x0 sits at xL = (x0 + 0.5) / 2^L - 0.5; plain x0 / 2^L would shift every coarse
// level by a quarter to half a pixel.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

namespace perch::frontend {

using ImagePyramid = std::vector<cv::Mat>;  // [0] is full resolution, CV_8UC1

// `levels` images (levels >= 1), each half the size of the previous one (rounded down).
// The input must be CV_8UC1; level 0 shares its data.
ImagePyramid BuildPyramid(const cv::Mat& image, int levels);

inline double LevelScale(int level) { return 1.0 / static_cast<double>(1 << level); }

inline Eigen::Vector2d ToLevel(const Eigen::Vector2d& uv0, int level) {
  const double s = LevelScale(level);
  return Eigen::Vector2d((uv0.x() + 0.5) * s - 0.5, (uv0.y() + 0.5) * s - 0.5);
}

inline Eigen::Vector2d FromLevel(const Eigen::Vector2d& uv_level, int level) {
  const double s = static_cast<double>(1 << level);
  return Eigen::Vector2d((uv_level.x() + 0.5) * s - 0.5, (uv_level.y() + 0.5) * s - 0.5);
}

// Bilinear interpolation of a CV_8UC1 image. The caller guarantees 0 <= x < cols - 1 and
// 0 <= y < rows - 1 (see IsInside).
inline float Bilinear(const cv::Mat& image, float x, float y) {
  const int x0 = static_cast<int>(x);
  const int y0 = static_cast<int>(y);
  const float ax = x - static_cast<float>(x0);
  const float ay = y - static_cast<float>(y0);
  const size_t step = image.step[0];
  const uint8_t* p = image.ptr<uint8_t>(y0) + x0;
  const float top = (1.0f - ax) * p[0] + ax * p[1];
  const float bottom = (1.0f - ax) * p[step] + ax * p[step + 1];
  return (1.0f - ay) * top + ay * bottom;
}

// True when the square of half-width `half` around (x, y) can be sampled with Bilinear.
inline bool IsInside(const cv::Mat& image, double x, double y, double half) {
  return x - half >= 0.0 && y - half >= 0.0 && x + half < image.cols - 1 &&
         y + half < image.rows - 1;
}

}  // namespace perch::frontend
