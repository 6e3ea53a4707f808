#pragma once
// A small RGB drawing surface with PNG output, so that modules without OpenCV access
// (landing/) can draw maps; OpenCV stays inside raster_image.cc. Pixel (x, y): column x,
// row y from the top. Drawing outside the image is clipped.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "mapping/point_cloud.h"

namespace perch::mapping {

class RgbImage {
 public:
  RgbImage(int width, int height, const Rgb& background);

  int width() const { return width_; }
  int height() const { return height_; }
  Rgb At(int x, int y) const;

  void Set(int x, int y, const Rgb& color);
  // Pixels [x0, x1) x [y0, y1).
  void FillRect(int x0, int y0, int x1, int y1, const Rgb& color);
  void DrawPolyline(const std::vector<Eigen::Vector2d>& points, const Rgb& color, int thickness);
  // thickness < 0 fills the circle.
  void DrawCircle(const Eigen::Vector2d& centre, double radius, const Rgb& color, int thickness);
  // `bottom_left` is the text's baseline start; height about 22 * scale pixels.
  void DrawText(const std::string& text, const Eigen::Vector2d& bottom_left, double scale,
                const Rgb& color);

  // Writes atomically; throws core::OutputError.
  void WritePng(const std::filesystem::path& path) const;

 private:
  int width_;
  int height_;
  std::vector<uint8_t> bgr_;  // OpenCV's channel order, row-major
};

}  // namespace perch::mapping
