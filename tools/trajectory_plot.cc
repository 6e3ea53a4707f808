#include "tools/trajectory_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/image_io.h"
#include "tools/plot_drawing.h"

namespace perch::tools {
namespace {

// The drawing helpers shared by the plot files.
using namespace plot;  // NOLINT(build/namespaces)

constexpr int kWidth = 1800;
constexpr int kHeight = 860;
const cv::Scalar kGroundTruth(40, 40, 40);

// Splits a polyline into dashes of `on` pixels separated by gaps of `off` pixels.
std::vector<std::vector<cv::Point2d>> Dashes(const std::vector<cv::Point2d>& points, double on,
                                             double off) {
  std::vector<std::vector<cv::Point2d>> dashes(1, {points.front()});
  double phase = 0.0;  // distance walked within the current dash or gap
  bool drawing = true;
  for (size_t k = 1; k < points.size(); ++k) {
    const cv::Point2d a = points[k - 1];
    const cv::Point2d d = points[k] - a;
    const double length = std::hypot(d.x, d.y);
    double walked = 0.0;
    while (length - walked > 1e-9) {
      const double step = std::min((drawing ? on : off) - phase, length - walked);
      walked += step;
      phase += step;
      const cv::Point2d p = a + d * (walked / length);
      if (drawing) dashes.back().push_back(p);
      if (phase < (drawing ? on : off)) continue;
      phase = 0.0;
      drawing = !drawing;
      if (drawing) dashes.push_back({p});
    }
  }
  return dashes;
}

// Draws inside the panel only, in 1/16 px so that dense paths stay smooth.
void DrawPath(cv::Mat* image, const Axes& axes, const std::vector<cv::Point2d>& points,
              const cv::Scalar& color, int thickness, bool dashed = false) {
  if (points.size() < 2) return;
  const std::vector<std::vector<cv::Point2d>> pieces =
      dashed ? Dashes(points, 12.0, 7.0) : std::vector<std::vector<cv::Point2d>>{points};
  const cv::Point2d origin(axes.area.x, axes.area.y);
  std::vector<std::vector<cv::Point>> fixed;
  for (const auto& piece : pieces) {
    if (piece.size() < 2) continue;
    fixed.emplace_back();
    for (const cv::Point2d& p : piece) fixed.back().push_back(ToFixed(p - origin));
  }
  cv::Mat clip = (*image)(axes.area);
  cv::polylines(clip, fixed, false, color, thickness, cv::LINE_AA, kSubpixelBits);
}

// Grid, frame, tick labels and axis labels of one panel.
void DrawAxes(cv::Mat* image, const Axes& axes, const std::string& x_label,
              const std::string& y_label, const std::string& title, double x_step, double y_step) {
  const cv::Rect& a = axes.area;
  DrawXTicks(image, axes, TicksEvery(axes.x, x_step));
  DrawYTicks(image, axes, TicksEvery(axes.y, y_step));
  cv::rectangle(*image, a, kText, 1, cv::LINE_AA);
  PutCentered(image, x_label, {a.x + a.width / 2, a.y + a.height + 52}, 0.65);
  PutVertical(image, y_label, {a.x - 72, a.y + a.height / 2}, 0.65);
  PutCentered(image, title, {a.x + a.width / 2, a.y - 18}, 0.7);
}

// Widens the shorter range so that one metre is as long on both axes.
void EqualizeScale(Range* x, Range* y, const cv::Rect& area) {
  const double metres_per_px = std::max(x->span() / area.width, y->span() / area.height);
  const auto widen = [](Range* r, double span) {
    const double mid = 0.5 * (r->lo + r->hi);
    r->lo = mid - 0.5 * span;
    r->hi = mid + 0.5 * span;
  };
  widen(x, metres_per_px * area.width);
  widen(y, metres_per_px * area.height);
}

Range Padded(double lo, double hi, double fraction, double min_span) {
  if (hi - lo < min_span) {
    const double mid = 0.5 * (lo + hi);
    lo = mid - 0.5 * min_span;
    hi = mid + 0.5 * min_span;
  }
  const double pad = fraction * (hi - lo);
  return {lo - pad, hi + pad};
}

void DrawScaleBar(cv::Mat* image, const Axes& axes, double length_m) {
  const double px = length_m / axes.x.span() * axes.area.width;
  const cv::Point right(axes.area.x + axes.area.width - 20, axes.area.y + axes.area.height - 24);
  const cv::Point left(static_cast<int>(std::lround(right.x - px)), right.y);
  cv::line(*image, left, right, kText, 3, cv::LINE_AA);
  cv::line(*image, left + cv::Point(0, -6), left + cv::Point(0, 6), kText, 2, cv::LINE_AA);
  cv::line(*image, right + cv::Point(0, -6), right + cv::Point(0, 6), kText, 2, cv::LINE_AA);
  char text[32];
  std::snprintf(text, sizeof(text), "%g m", length_m);
  PutCentered(image, text, {(left.x + right.x) / 2, right.y - 16}, 0.55);
}

void DrawTopView(cv::Mat* image, const TrajectoryPlot& plot, const cv::Rect& area) {
  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
  const auto extend = [&](const std::vector<Eigen::Vector2d>& points) {
    for (const Eigen::Vector2d& p : points) {
      x_lo = std::min(x_lo, p.x());
      x_hi = std::max(x_hi, p.x());
      y_lo = std::min(y_lo, p.y());
      y_hi = std::max(y_hi, p.y());
    }
  };
  extend(plot.ground_truth_m);
  for (const PlotSeries& series : plot.estimates) extend(series.path_m);
  if (!std::isfinite(x_lo)) x_lo = x_hi = y_lo = y_hi = 0.0;
  Axes axes{area, Padded(x_lo, x_hi, 0.05, 1.0), Padded(y_lo, y_hi, 0.05, 1.0)};
  EqualizeScale(&axes.x, &axes.y, area);
  const double step = NiceStep(std::max(axes.x.span(), axes.y.span()), 8);
  DrawAxes(image, axes, plot.plane_x_label, plot.plane_y_label, "top view (estimates aligned)",
           step, step);

  const auto to_pixels = [&](const std::vector<Eigen::Vector2d>& points) {
    std::vector<cv::Point2d> pixels;
    for (const Eigen::Vector2d& p : points) pixels.push_back(axes.ToPixel(p.x(), p.y()));
    return pixels;
  };
  for (size_t i = 0; i < plot.estimates.size(); ++i) {
    DrawPath(image, axes, to_pixels(plot.estimates[i].path_m), SeriesColor(i), 2);
  }
  // Dashed and on top, so an estimate lying on the ground truth still shows both.
  const std::vector<cv::Point2d> gt = to_pixels(plot.ground_truth_m);
  DrawPath(image, axes, gt, kGroundTruth, 1, true);
  if (!gt.empty()) {
    cv::circle(*image, gt.front(), 7, kGroundTruth, 2, cv::LINE_AA);
    PutText(image, "start", cv::Point(gt.front()) + cv::Point(10, -10), 0.55);
  }
  DrawScaleBar(image, axes, step);
}

void DrawErrorPanel(cv::Mat* image, const TrajectoryPlot& plot, const cv::Rect& area) {
  double x_lo = INFINITY, x_hi = -INFINITY, e_hi = 0.0;
  for (const PlotSeries& series : plot.estimates) {
    for (const double x : series.error_x) {
      x_lo = std::min(x_lo, x);
      x_hi = std::max(x_hi, x);
    }
    for (const double e : series.error_m) e_hi = std::max(e_hi, e);
  }
  if (!std::isfinite(x_lo)) x_lo = x_hi = 0.0;
  Axes axes{area, {x_lo, x_hi > x_lo ? x_hi : x_lo + 1.0}, {0.0, e_hi > 0.0 ? 1.08 * e_hi : 1.0}};
  DrawAxes(image, axes, plot.error_x_label, "translation error [m]", "absolute translation error",
           NiceStep(axes.x.span(), 8), NiceStep(axes.y.span(), 6));
  for (size_t i = 0; i < plot.estimates.size(); ++i) {
    const PlotSeries& series = plot.estimates[i];
    std::vector<cv::Point2d> pixels;
    for (size_t k = 0; k < series.error_x.size() && k < series.error_m.size(); ++k) {
      pixels.push_back(axes.ToPixel(series.error_x[k], series.error_m[k]));
    }
    DrawPath(image, axes, pixels, SeriesColor(i), 2);
  }
}

// One row of coloured line samples and labels, centred under the title.
void DrawLegend(cv::Mat* image, const TrajectoryPlot& plot, int y) {
  std::vector<std::pair<std::string, cv::Scalar>> entries = {{"ground truth", kGroundTruth}};
  for (size_t i = 0; i < plot.estimates.size(); ++i) {
    entries.emplace_back(plot.estimates[i].label, SeriesColor(i));
  }
  constexpr int kSample = 40;
  constexpr int kGap = 36;
  int total = 0;
  for (const auto& entry : entries)
    total += kSample + 10 + TextSize(entry.first, 0.65).width + kGap;
  int x = (kWidth - total + kGap) / 2;
  for (size_t i = 0; i < entries.size(); ++i) {
    const auto& [label, color] = entries[i];
    if (i == 0) {  // the ground truth, dashed as in the top view
      cv::line(*image, {x, y}, {x + 16, y}, color, 3, cv::LINE_AA);
      cv::line(*image, {x + 24, y}, {x + kSample, y}, color, 3, cv::LINE_AA);
    } else {
      cv::line(*image, {x, y}, {x + kSample, y}, color, 3, cv::LINE_AA);
    }
    x += kSample + 10;
    PutText(image, label, {x, y + 7}, 0.65);
    x += TextSize(label, 0.65).width + kGap;
  }
}

}  // namespace

void WriteTrajectoryPlot(const TrajectoryPlot& plot, const std::filesystem::path& png_path) {
  cv::Mat image(kHeight, kWidth, CV_8UC3, kWhite);
  PutCentered(&image, plot.title, {kWidth / 2, 28}, 0.8, 2);
  DrawLegend(&image, plot, 70);
  DrawTopView(&image, plot, cv::Rect(110, 140, 640, 620));
  DrawErrorPanel(&image, plot, cv::Rect(930, 140, 840, 620));
  core::WriteImageAtomic(png_path, image);
}

}  // namespace perch::tools
