#include "mapping/raster_image.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/image_io.h"

namespace perch::mapping {
namespace {

cv::Scalar Bgr(const Rgb& color) { return cv::Scalar(color[2], color[1], color[0]); }

// OpenCV draws with fixed-point coordinates: 4 fractional bits keep sub-pixel positions.
constexpr int kShift = 4;
cv::Point Fixed(const Eigen::Vector2d& p) {
  return cv::Point(static_cast<int>(std::lround(p.x() * (1 << kShift))),
                   static_cast<int>(std::lround(p.y() * (1 << kShift))));
}

}  // namespace

RgbImage::RgbImage(int width, int height, const Rgb& background)
    : width_(std::max(1, width)),
      height_(std::max(1, height)),
      bgr_(static_cast<size_t>(width_) * height_ * 3) {
  for (size_t i = 0; i < bgr_.size(); i += 3) {
    bgr_[i] = background[2];
    bgr_[i + 1] = background[1];
    bgr_[i + 2] = background[0];
  }
}

Rgb RgbImage::At(int x, int y) const {
  const size_t i = (static_cast<size_t>(y) * width_ + x) * 3;
  return {bgr_[i + 2], bgr_[i + 1], bgr_[i]};
}

void RgbImage::Set(int x, int y, const Rgb& color) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  const size_t i = (static_cast<size_t>(y) * width_ + x) * 3;
  bgr_[i] = color[2];
  bgr_[i + 1] = color[1];
  bgr_[i + 2] = color[0];
}

void RgbImage::FillRect(int x0, int y0, int x1, int y1, const Rgb& color) {
  for (int y = std::max(0, y0); y < std::min(height_, y1); ++y) {
    for (int x = std::max(0, x0); x < std::min(width_, x1); ++x) Set(x, y, color);
  }
}

void RgbImage::DrawPolyline(const std::vector<Eigen::Vector2d>& points, const Rgb& color,
                            int thickness) {
  if (points.size() < 2) return;
  cv::Mat image(height_, width_, CV_8UC3, bgr_.data());
  std::vector<cv::Point> fixed;
  for (const Eigen::Vector2d& p : points) fixed.push_back(Fixed(p));
  cv::polylines(image, fixed, false, Bgr(color), std::max(1, thickness), cv::LINE_AA, kShift);
}

void RgbImage::DrawCircle(const Eigen::Vector2d& centre, double radius, const Rgb& color,
                          int thickness) {
  cv::Mat image(height_, width_, CV_8UC3, bgr_.data());
  cv::circle(image, Fixed(centre), static_cast<int>(std::lround(radius * (1 << kShift))),
             Bgr(color), thickness < 0 ? cv::FILLED : std::max(1, thickness), cv::LINE_AA, kShift);
}

void RgbImage::DrawText(const std::string& text, const Eigen::Vector2d& bottom_left, double scale,
                        const Rgb& color) {
  cv::Mat image(height_, width_, CV_8UC3, bgr_.data());
  cv::putText(image, text,
              cv::Point(static_cast<int>(std::lround(bottom_left.x())),
                        static_cast<int>(std::lround(bottom_left.y()))),
              cv::FONT_HERSHEY_SIMPLEX, scale, Bgr(color), std::max(1, static_cast<int>(scale * 2)),
              cv::LINE_AA);
}

void RgbImage::WritePng(const std::filesystem::path& path) const {
  const cv::Mat image(height_, width_, CV_8UC3, const_cast<uint8_t*>(bgr_.data()));
  core::WriteImageAtomic(path, image);
}

}  // namespace perch::mapping
