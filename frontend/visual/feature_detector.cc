#include "frontend/visual/feature_detector.h"

#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>

namespace perch::frontend {

FeatureDetector::FeatureDetector(const DetectorConfig& config, int width, int height)
    : config_(config),
      width_(width),
      height_(height),
      grid_cols_((width + config.grid_cell_px - 1) / config.grid_cell_px),
      grid_rows_((height + config.grid_cell_px - 1) / config.grid_cell_px) {}

int FeatureDetector::CellIndex(const Eigen::Vector2d& uv_px) const {
  const int col = std::clamp(static_cast<int>(uv_px.x()) / config_.grid_cell_px, 0, grid_cols_ - 1);
  const int row = std::clamp(static_cast<int>(uv_px.y()) / config_.grid_cell_px, 0, grid_rows_ - 1);
  return row * grid_cols_ + col;
}

bool FeatureDetector::InsideBorder(const Eigen::Vector2d& uv_px) const {
  const double b = config_.border_px;
  return uv_px.x() >= b && uv_px.y() >= b && uv_px.x() <= width_ - 1 - b &&
         uv_px.y() <= height_ - 1 - b;
}

void FeatureDetector::DetectCorners(const ImagePyramid& pyramid, const std::vector<bool>& occupied,
                                    std::vector<Feature>* best) const {
  const int levels = std::min<int>(config_.levels, static_cast<int>(pyramid.size()));
  std::vector<cv::KeyPoint> keypoints;
  for (int level = 0; level < levels; ++level) {
    keypoints.clear();
    cv::FAST(pyramid[level], keypoints, config_.fast_threshold, true);
    for (const cv::KeyPoint& keypoint : keypoints) {
      const Eigen::Vector2d uv = FromLevel(Eigen::Vector2d(keypoint.pt.x, keypoint.pt.y), level);
      if (!InsideBorder(uv)) continue;
      const int cell = CellIndex(uv);
      if (occupied[cell] || keypoint.response <= (*best)[cell].score) continue;
      Feature& feature = (*best)[cell];
      feature.uv_px = uv;
      feature.level = level;
      feature.type = FeatureType::kCorner;
      feature.score = keypoint.response;
    }
  }
}

void FeatureDetector::DetectEdgelets(const cv::Mat& level1, const std::vector<bool>& occupied,
                                     std::vector<Feature>* best) const {
  const int cell1 = config_.grid_cell_px / 2;  // the cell size at level 1
  for (int cell = 0; cell < num_cells(); ++cell) {
    if (occupied[cell] || (*best)[cell].score > 0.0) continue;
    const int x0 = (cell % grid_cols_) * cell1;
    const int y0 = (cell / grid_cols_) * cell1;
    const int x_begin = std::max(1, x0);
    const int y_begin = std::max(1, y0);
    const int x_end = std::min(level1.cols - 1, x0 + cell1);
    const int y_end = std::min(level1.rows - 1, y0 + cell1);
    double best_sq = config_.edgelet_min_gradient * config_.edgelet_min_gradient;
    for (int y = y_begin; y < y_end; ++y) {
      const uint8_t* row = level1.ptr<uint8_t>(y);
      for (int x = x_begin; x < x_end; ++x) {
        const double gx = 0.5 * (row[x + 1] - row[x - 1]);
        const double gy = 0.5 * (level1.ptr<uint8_t>(y + 1)[x] - level1.ptr<uint8_t>(y - 1)[x]);
        const double sq = gx * gx + gy * gy;
        if (sq <= best_sq) continue;
        const Eigen::Vector2d uv = FromLevel(Eigen::Vector2d(x, y), 1);
        if (!InsideBorder(uv)) continue;
        best_sq = sq;
        Feature& feature = (*best)[cell];
        feature.uv_px = uv;
        feature.level = 1;
        feature.type = FeatureType::kEdgelet;
        feature.grad_dir = Eigen::Vector2d(gx, gy).normalized();
        feature.score = std::sqrt(sq);
      }
    }
  }
}

std::vector<Feature> FeatureDetector::Detect(
    const ImagePyramid& pyramid, const std::vector<Eigen::Vector2d>& occupied_px) const {
  std::vector<bool> occupied(static_cast<size_t>(num_cells()), false);
  for (const Eigen::Vector2d& uv : occupied_px) occupied[CellIndex(uv)] = true;
  std::vector<Feature> best(static_cast<size_t>(num_cells()));
  for (Feature& feature : best) feature.score = 0.0;
  DetectCorners(pyramid, occupied, &best);
  if (config_.edgelets && pyramid.size() > 1) DetectEdgelets(pyramid[1], occupied, &best);
  std::vector<Feature> features;
  for (const Feature& feature : best) {
    if (feature.score > 0.0) features.push_back(feature);
  }
  std::stable_sort(features.begin(), features.end(), [](const Feature& a, const Feature& b) {
    if (a.type != b.type) return a.type == FeatureType::kCorner;
    return a.score > b.score;
  });
  if (static_cast<int>(features.size()) > config_.max_features) {
    features.resize(static_cast<size_t>(config_.max_features));
  }
  return features;
}

}  // namespace perch::frontend
