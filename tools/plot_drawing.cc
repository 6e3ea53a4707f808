#include "tools/plot_drawing.h"

#include <algorithm>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace perch::tools::plot {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kGrid(225, 225, 225);

std::string FormatTick(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char text[32];
  std::snprintf(text, sizeof(text), "%.*f", decimals,
                std::abs(value) < 0.5 * step * 1e-6 ? 0.0 : value);
  return text;
}

}  // namespace

cv::Scalar SeriesColor(size_t index) {
  static const cv::Scalar kColors[] = {{180, 119, 31},  {14, 127, 255},  {44, 160, 44},
                                       {40, 39, 214},   {189, 103, 148}, {75, 86, 140},
                                       {194, 119, 227}, {34, 189, 188},  {207, 190, 23}};
  return kColors[index % (sizeof(kColors) / sizeof(kColors[0]))];
}

cv::Point ToFixed(const cv::Point2d& p) {
  const double unit = 1 << kSubpixelBits;
  return {static_cast<int>(std::lround(p.x * unit)), static_cast<int>(std::lround(p.y * unit))};
}

void PutText(cv::Mat* image, const std::string& text, cv::Point origin, double scale,
             const cv::Scalar& color, int thickness) {
  cv::putText(*image, text, origin, kFont, scale, color, thickness, cv::LINE_AA);
}

cv::Size TextSize(const std::string& text, double scale, int thickness) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, thickness, &baseline);
}

void PutCentered(cv::Mat* image, const std::string& text, cv::Point center, double scale,
                 int thickness) {
  const cv::Size size = TextSize(text, scale, thickness);
  PutText(image, text, {center.x - size.width / 2, center.y + size.height / 2}, scale, kText,
          thickness);
}

void PutVertical(cv::Mat* image, const std::string& text, cv::Point center, double scale) {
  const cv::Size size = TextSize(text, scale);
  cv::Mat label(size.height + 8, size.width + 4, CV_8UC3, kWhite);
  PutText(&label, text, {2, size.height + 2}, scale);
  cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect target(center.x - label.cols / 2, center.y - label.rows / 2, label.cols,
                        label.rows);
  cv::Mat roi = (*image)(target & cv::Rect(0, 0, image->cols, image->rows));
  cv::min(roi, label(cv::Rect(0, 0, roi.cols, roi.rows)), roi);  // dark text over white
}

double NiceStep(double span, int target) {
  const double raw = span / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double factor : {1.0, 2.0, 5.0}) {
    if (factor * magnitude >= raw) return factor * magnitude;
  }
  return 10.0 * magnitude;
}

std::vector<Tick> TicksEvery(const Range& range, double step) {
  std::vector<Tick> ticks;
  for (double u = std::ceil(range.lo / step) * step; u <= range.hi + 1e-9 * step; u += step) {
    ticks.push_back({u, FormatTick(u, step)});
  }
  return ticks;
}

void DrawXTicks(cv::Mat* image, const Axes& axes, const std::vector<Tick>& ticks) {
  const cv::Rect& a = axes.area;
  for (const Tick& tick : ticks) {
    const int px = static_cast<int>(std::lround(axes.PixelX(tick.value)));
    cv::line(*image, {px, a.y}, {px, a.y + a.height}, kGrid, 1, cv::LINE_AA);
    cv::line(*image, {px, a.y + a.height}, {px, a.y + a.height + 6}, kText, 1, cv::LINE_AA);
    PutCentered(image, tick.label, {px, a.y + a.height + 22}, 0.55);
  }
}

int DrawYTicks(cv::Mat* image, const Axes& axes, const std::vector<Tick>& ticks) {
  const cv::Rect& a = axes.area;
  int widest = 0;
  for (const Tick& tick : ticks) {
    const int py = static_cast<int>(std::lround(axes.PixelY(tick.value)));
    cv::line(*image, {a.x, py}, {a.x + a.width, py}, kGrid, 1, cv::LINE_AA);
    cv::line(*image, {a.x - 6, py}, {a.x, py}, kText, 1, cv::LINE_AA);
    const cv::Size size = TextSize(tick.label, 0.55);
    PutText(image, tick.label, {a.x - 10 - size.width, py + size.height / 2}, 0.55);
    widest = std::max(widest, size.width);
  }
  return widest;
}

}  // namespace perch::tools::plot
