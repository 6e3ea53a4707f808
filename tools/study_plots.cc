#include "tools/study_plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/image_io.h"
#include "tools/plot_drawing.h"
#include "tools/study_stats.h"

namespace perch::tools {
namespace {

// The drawing helpers shared by the plot files.
using namespace plot;  // NOLINT(build/namespaces)

constexpr int kPlotLeft = 120;
constexpr int kPlotWidth = 1040;

// `color` at `alpha` over white, for fills that must not hide what lies under them.
cv::Scalar Tint(const cv::Scalar& color, double alpha) {
  return color * alpha + kWhite * (1.0 - alpha);
}

// Widens an empty range around its value, then pads it by `fraction` on both sides.
Range Padded(double lo, double hi, double fraction) {
  if (!(lo < hi)) {
    const double half = lo != 0.0 ? 0.1 * std::abs(lo) : 0.5;
    lo -= half;
    hi += half;
  }
  const double pad = fraction * (hi - lo);
  return {lo - pad, hi + pad};
}

cv::Point Rounded(const cv::Point2d& p) {
  return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

void Circle(cv::Mat* image, const cv::Point2d& center, int radius_px, const cv::Scalar& color,
            int thickness) {
  cv::circle(*image, ToFixed(center), radius_px << kSubpixelBits, color, thickness, cv::LINE_AA,
             kSubpixelBits);
}

void Line(cv::Mat* image, const cv::Point2d& a, const cv::Point2d& b, const cv::Scalar& color,
          int thickness) {
  cv::line(*image, ToFixed(a), ToFixed(b), color, thickness, cv::LINE_AA, kSubpixelBits);
}

// Powers of ten, with 2 and 5 times them when the axis spans two decades or less; linear
// ticks (at their logarithms) when that gives fewer than two.
std::vector<Tick> LogTicks(const Range& decades) {
  const bool fine = decades.span() <= 2.0;
  std::vector<Tick> ticks;
  for (int e = static_cast<int>(std::floor(decades.lo)); e <= std::ceil(decades.hi); ++e) {
    for (const double mantissa : {1.0, 2.0, 5.0}) {
      if (mantissa > 1.0 && !fine) break;
      const double value = std::log10(mantissa) + e;
      if (value < decades.lo - 1e-9 || value > decades.hi + 1e-9) continue;
      char text[32];
      std::snprintf(text, sizeof(text), "%g", mantissa * std::pow(10.0, e));
      ticks.push_back({value, text});
    }
  }
  if (ticks.size() >= 2) return ticks;
  const Range linear{std::pow(10.0, decades.lo), std::pow(10.0, decades.hi)};
  ticks = TicksEvery(linear, NiceStep(linear.span(), 6));
  for (Tick& tick : ticks) tick.value = std::log10(tick.value);
  return ticks;
}

// Horizontal grid lines with their tick labels on the left, and the y-axis label.
void DrawYAxis(cv::Mat* image, const Axes& axes, const std::string& y_label) {
  const cv::Rect& a = axes.area;
  const int widest = DrawYTicks(image, axes, TicksEvery(axes.y, NiceStep(axes.y.span(), 6)));
  // Beside the widest tick label, which depends on the data's magnitude.
  PutVertical(image, y_label, {a.x - widest - 30, a.y + a.height / 2}, 0.65);
}

// Vertical grid lines with their tick labels below, and the x-axis label.
void DrawXAxis(cv::Mat* image, const Axes& axes, const std::string& x_label) {
  const cv::Rect& a = axes.area;
  DrawXTicks(image, axes,
             axes.log_x ? LogTicks(axes.x) : TicksEvery(axes.x, NiceStep(axes.x.span(), 8)));
  PutCentered(image, x_label, {a.x + a.width / 2, a.y + a.height + 52}, 0.65);
}

std::vector<double> Finite(const std::vector<double>& values) {
  std::vector<double> finite;
  for (const double v : values) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  return finite;
}

// Offsets in [-0.5, 0.5) from the golden-ratio sequence: spread evenly, the same each run.
double Jitter(size_t k) {
  const double u = 0.5 + (k + 1) * 0.6180339887498949;
  return u - std::floor(u) - 0.5;
}

void DrawBox(cv::Mat* image, const Axes& axes, double center_x, double width,
             const std::vector<double>& values, const cv::Scalar& color) {
  const TukeyBox box = ComputeTukeyBox(values);
  const auto at = [&](double dx, double v) { return cv::Point2d(center_x + dx, axes.PixelY(v)); };
  const double half = 0.5 * width;
  const cv::Rect body(Rounded(at(-half, box.q3)), Rounded(at(half, box.q1)));
  cv::rectangle(*image, body, Tint(color, 0.25), cv::FILLED);
  for (size_t k = 0; k < values.size(); ++k) {
    Circle(image, at(0.8 * width * Jitter(k), values[k]), 3, color, cv::FILLED);
  }
  cv::rectangle(*image, body, color, 2, cv::LINE_AA);
  Line(image, at(-half, box.median), at(half, box.median), kText, 3);
  const std::pair<double, double> whiskers[] = {{box.q1, box.whisker_low},
                                                {box.q3, box.whisker_high}};
  for (const auto& [from, to] : whiskers) {
    Line(image, at(0.0, from), at(0.0, to), kText, 2);
    Line(image, at(-0.25 * width, to), at(0.25 * width, to), kText, 2);
  }
  for (const double v : box.outliers) Circle(image, at(0.0, v), 7, color, 2);
}

// Label and count under a group, the label shrunk to fit its slot.
void DrawGroupLabel(cv::Mat* image, const std::string& label, size_t count, int center_x,
                    int slot_width, int y) {
  double scale = 0.6;
  while (scale > 0.35 && TextSize(label, scale).width > slot_width - 8) scale -= 0.05;
  PutCentered(image, label, {center_x, y}, scale);
  PutCentered(image, "n = " + std::to_string(count), {center_x, y + 24}, 0.5);
}

// One legend entry per series (line and marker), in rows centred under the title; returns
// the y of the row after the last.
int DrawLegend(cv::Mat* image, const std::vector<LinePlotSeries>& series, int y) {
  constexpr int kSample = 40;
  constexpr int kGap = 36;
  constexpr int kRowHeight = 32;
  const auto entry_width = [&](size_t i) {
    return kSample + 10 + TextSize(series[i].label, 0.65).width + kGap;
  };
  for (size_t first = 0; first < series.size(); y += kRowHeight) {
    size_t end = first;
    int total = 0;
    while (end < series.size() &&
           (end == first || total + entry_width(end) <= kStudyPlotWidth - 80)) {
      total += entry_width(end++);
    }
    int x = (kStudyPlotWidth - total + kGap) / 2;
    for (size_t i = first; i < end; ++i) {
      cv::line(*image, {x, y}, {x + kSample, y}, SeriesColor(i), 3, cv::LINE_AA);
      cv::circle(*image, {x + kSample / 2, y}, 5, SeriesColor(i), cv::FILLED, cv::LINE_AA);
      PutText(image, series[i].label, {x + kSample + 10, y + 7}, 0.65);
      x += entry_width(i);
    }
    first = end;
  }
  return y;
}

bool Drawable(double x, double y, bool log_x) {
  return std::isfinite(x) && std::isfinite(y) && (!log_x || x > 0.0);
}

void CheckSizes(const LinePlotSeries& series) {
  const std::string name = "WriteLinePlot: series '" + series.label + "' has ";
  if (series.x.size() != series.y.size()) {
    throw std::invalid_argument(name + std::to_string(series.x.size()) + " x and " +
                                std::to_string(series.y.size()) + " y values");
  }
  if (series.y_low.size() != series.y_high.size() ||
      (!series.y_low.empty() && series.y_low.size() != series.y.size())) {
    throw std::invalid_argument(name + std::to_string(series.y_low.size()) + " y_low and " +
                                std::to_string(series.y_high.size()) + " y_high values for " +
                                std::to_string(series.y.size()) + " y values");
  }
}

// The band over `clip` at 20 % opacity, so that grid lines and other bands show through.
void DrawBand(cv::Mat* clip, const Axes& axes, const LinePlotSeries& series,
              const cv::Scalar& color) {
  std::vector<cv::Point> lower, upper;
  for (size_t k = 0; k < series.y_low.size(); ++k) {
    if (!Drawable(series.x[k], series.y_low[k], axes.log_x) ||
        !Drawable(series.x[k], series.y_high[k], axes.log_x)) {
      continue;
    }
    const cv::Point2d origin(axes.area.x, axes.area.y);
    lower.push_back(ToFixed(axes.ToPixel(series.x[k], series.y_low[k]) - origin));
    upper.push_back(ToFixed(axes.ToPixel(series.x[k], series.y_high[k]) - origin));
  }
  if (lower.size() < 2) return;
  lower.insert(lower.end(), upper.rbegin(), upper.rend());
  cv::Mat overlay = clip->clone();
  cv::fillPoly(overlay, std::vector<std::vector<cv::Point>>{lower}, color, cv::LINE_AA,
               kSubpixelBits);
  cv::addWeighted(overlay, 0.2, *clip, 0.8, 0.0, *clip);
}

void DrawSeries(cv::Mat* clip, const Axes& axes, const LinePlotSeries& series,
                const cv::Scalar& color) {
  const cv::Point2d origin(axes.area.x, axes.area.y);
  std::vector<cv::Point2d> points;
  for (size_t k = 0; k < series.x.size(); ++k) {
    if (Drawable(series.x[k], series.y[k], axes.log_x)) {
      points.push_back(axes.ToPixel(series.x[k], series.y[k]) - origin);
    }
  }
  for (size_t k = 1; k < points.size(); ++k) Line(clip, points[k - 1], points[k], color, 2);
  for (const cv::Point2d& p : points) Circle(clip, p, 5, color, cv::FILLED);
}

}  // namespace

void WriteBoxPlot(const BoxPlot& plot, const std::filesystem::path& png_path) {
  cv::Mat image(kStudyPlotHeight, kStudyPlotWidth, CV_8UC3, kWhite);
  PutCentered(&image, plot.title, {kStudyPlotWidth / 2, 28}, 0.8, 2);

  std::vector<std::vector<double>> values;
  double lo = INFINITY, hi = -INFINITY;
  for (const BoxPlotGroup& group : plot.groups) {
    values.push_back(Finite(group.values));
    for (const double v : values.back()) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (!std::isfinite(lo)) lo = hi = 0.0;
  Axes axes{cv::Rect(kPlotLeft, 70, kPlotWidth, 640), {0.0, 1.0}, Padded(lo, hi, 0.06)};
  DrawYAxis(&image, axes, plot.y_label);

  const double slot = static_cast<double>(axes.area.width) / std::max<size_t>(1, values.size());
  const double box_width = std::min(0.5 * slot, 140.0);
  for (size_t i = 0; i < values.size(); ++i) {
    const double center_x = axes.area.x + (i + 0.5) * slot;
    if (!values[i].empty()) DrawBox(&image, axes, center_x, box_width, values[i], SeriesColor(i));
    DrawGroupLabel(&image, plot.groups[i].label, values[i].size(),
                   static_cast<int>(std::lround(center_x)), static_cast<int>(slot),
                   axes.area.y + axes.area.height + 24);
  }
  cv::rectangle(image, axes.area, kText, 1, cv::LINE_AA);
  core::WriteImageAtomic(png_path, image);
}

void WriteLinePlot(const LinePlot& plot, const std::filesystem::path& png_path) {
  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
  const auto extend = [&](double x, double y) {
    if (!Drawable(x, y, plot.log_x)) return;
    x = plot.log_x ? std::log10(x) : x;
    x_lo = std::min(x_lo, x);
    x_hi = std::max(x_hi, x);
    y_lo = std::min(y_lo, y);
    y_hi = std::max(y_hi, y);
  };
  for (const LinePlotSeries& series : plot.series) {
    CheckSizes(series);
    for (size_t k = 0; k < series.x.size(); ++k) {
      extend(series.x[k], series.y[k]);
      if (series.y_low.empty()) continue;
      extend(series.x[k], series.y_low[k]);
      extend(series.x[k], series.y_high[k]);
    }
  }
  if (!std::isfinite(x_lo)) x_lo = x_hi = y_lo = y_hi = 0.0;

  cv::Mat image(kStudyPlotHeight, kStudyPlotWidth, CV_8UC3, kWhite);
  PutCentered(&image, plot.title, {kStudyPlotWidth / 2, 28}, 0.8, 2);
  const int top = DrawLegend(&image, plot.series, 70) + 8;
  constexpr int kBottom = 715;
  Axes axes{cv::Rect(kPlotLeft, top, kPlotWidth, kBottom - top), Padded(x_lo, x_hi, 0.04),
            Padded(y_lo, y_hi, 0.08), plot.log_x};
  DrawXAxis(&image, axes, plot.x_label);
  DrawYAxis(&image, axes, plot.y_label);
  cv::Mat clip = image(axes.area);
  for (size_t i = 0; i < plot.series.size(); ++i) {
    DrawBand(&clip, axes, plot.series[i], SeriesColor(i));
  }
  for (size_t i = 0; i < plot.series.size(); ++i) {
    DrawSeries(&clip, axes, plot.series[i], SeriesColor(i));
  }
  cv::rectangle(image, axes.area, kText, 1, cv::LINE_AA);
  core::WriteImageAtomic(png_path, image);
}

}  // namespace perch::tools
