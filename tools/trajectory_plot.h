#pragma once
// The evaluation figure as a PNG: a top view of the aligned estimates over the ground
// truth (equal axis scales, ticks in metres, a scale bar) beside the translation error of
// each estimate over time. Drawn with OpenCV; this header keeps OpenCV out of its users.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace perch::tools {

struct PlotSeries {
  std::string label;
  std::vector<Eigen::Vector2d> path_m;  // aligned positions, projected on the plot plane
  std::vector<double> error_x;          // time [s] (or pose index) of each error
  std::vector<double> error_m;          // translation error at that time
};

struct TrajectoryPlot {
  std::string title;
  std::string plane_x_label = "x [m]";
  std::string plane_y_label = "y [m]";
  std::string error_x_label = "time [s]";
  std::vector<Eigen::Vector2d> ground_truth_m;
  std::vector<PlotSeries> estimates;
};

// Throws core::OutputError when the image cannot be encoded or written.
void WriteTrajectoryPlot(const TrajectoryPlot& plot, const std::filesystem::path& png_path);

}  // namespace perch::tools
