#pragma once
// Drawing pieces shared by the PNG figures of tools/trajectory_plot.cc and
// tools/study_plots.cc, so that both keep one look: colours, text, ticks and axes. Internal
// to those two files, which is why this header may include OpenCV: their public headers
// stay free of it.

#include <cmath>
#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace perch::tools::plot {

// Fractional bits of the fixed-point coordinates handed to OpenCV (1/16 px).
constexpr int kSubpixelBits = 4;
inline const cv::Scalar kWhite(255, 255, 255);
inline const cv::Scalar kText(30, 30, 30);

// Matplotlib's "tab10" colours (BGR) without grey, which marks a ground truth; cycles.
cv::Scalar SeriesColor(size_t index);

struct Range {
  double lo = 0.0;
  double hi = 1.0;
  double span() const { return hi - lo; }
};

// Maps data coordinates into a pixel rectangle (y up); with log_x, x is in decades.
struct Axes {
  cv::Rect area;
  Range x;
  Range y;
  bool log_x = false;

  double PixelX(double axis_u) const { return area.x + (axis_u - x.lo) / x.span() * area.width; }
  double PixelY(double v) const {
    return area.y + area.height - (v - y.lo) / y.span() * area.height;
  }
  cv::Point2d ToPixel(double u, double v) const {
    return {PixelX(log_x ? std::log10(u) : u), PixelY(v)};
  }
};

// `p` in the fixed-point units of kSubpixelBits.
cv::Point ToFixed(const cv::Point2d& p);

void PutText(cv::Mat* image, const std::string& text, cv::Point origin, double scale,
             const cv::Scalar& color = kText, int thickness = 1);
cv::Size TextSize(const std::string& text, double scale, int thickness = 1);
void PutCentered(cv::Mat* image, const std::string& text, cv::Point center, double scale,
                 int thickness = 1);
// Text turned 90 degrees counter-clockwise, centred on `center` (for y-axis labels).
void PutVertical(cv::Mat* image, const std::string& text, cv::Point center, double scale);

// 1, 2 or 5 times a power of ten, giving about `target` intervals over `span`.
double NiceStep(double span, int target);

struct Tick {
  double value;  // in axis units (decades on a log axis)
  std::string label;
};

// The multiples of `step` within `range`, labelled with the decimals that `step` needs.
std::vector<Tick> TicksEvery(const Range& range, double step);

// Vertical grid lines at `ticks`, with tick marks and labels below the axes.
void DrawXTicks(cv::Mat* image, const Axes& axes, const std::vector<Tick>& ticks);
// Horizontal grid lines at `ticks`, with tick marks and labels left of the axes; returns the
// width of the widest label, for placing the axis label beside it.
int DrawYTicks(cv::Mat* image, const Axes& axes, const std::vector<Tick>& ticks);

}  // namespace perch::tools::plot
