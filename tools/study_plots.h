#pragma once
// Figures of a Monte Carlo study as PNGs of kStudyPlotWidth x kStudyPlotHeight pixels, in
// the look of tools/trajectory_plot.h: a metric per pipeline over seeds as box plots, and
// metrics against a segment length or a swept parameter as lines. Group or series i has
// matplotlib's tab10 colour i (grey left out), as the trajectory plot's estimates. Drawn
// with OpenCV; this header keeps OpenCV out of its users.

#include <filesystem>
#include <string>
#include <vector>

namespace perch::tools {

constexpr int kStudyPlotWidth = 1200;
constexpr int kStudyPlotHeight = 800;

struct BoxPlotGroup {
  std::string label;
  std::vector<double> values;  // non-finite values (failed runs) are left out
};

struct BoxPlot {
  std::string title;
  std::string y_label;
  std::vector<BoxPlotGroup> groups;  // drawn left to right, each with its count under it
};

// Tukey box plots (tools/study_stats.h ComputeTukeyBox): the box from Q1 to Q3 with the
// median line, whiskers to the last values within 1.5 IQR, outliers as circles, and every
// value as a small dot, jittered sideways by a fixed sequence so that the same values
// give the same image. Throws core::OutputError when the image cannot be written.
void WriteBoxPlot(const BoxPlot& plot, const std::filesystem::path& png_path);

struct LinePlotSeries {
  std::string label;
  std::vector<double> x, y;  // joined in the given order
  // Optional band (e.g. min..max over seeds): both empty or both of y's size.
  std::vector<double> y_low, y_high;
};

struct LinePlot {
  std::string title, x_label, y_label;
  std::vector<LinePlotSeries> series;
  bool log_x = false;  // logarithmic x axis; points with x <= 0 are then left out
};

// Lines with markers, shaded bands and a legend row under the title, for "drift vs
// segment length" and "metric vs swept parameter". Points with a non-finite coordinate are
// left out. Throws std::invalid_argument when a series' sizes disagree and
// core::OutputError when the image cannot be written.
void WriteLinePlot(const LinePlot& plot, const std::filesystem::path& png_path);

}  // namespace perch::tools
