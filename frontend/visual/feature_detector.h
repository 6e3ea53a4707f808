#pragma once
// New features for a keyframe, at most one per grid cell (SVO, ICRA 2014, sec. V): the
// strongest FAST corner (cv::FAST with non-maximum suppression, on every detection level)
// of each cell that holds no tracked feature yet; in cells without a corner, an edgelet at
// the strongest gradient of pyramid level 1 (SVO 2.0's answer to low texture), kept with its
// gradient direction. Corners outrank edgelets when max_features truncates the list.

#include <Eigen/Core>
#include <vector>

#include "frontend/visual/feature.h"
#include "frontend/visual/image_pyramid.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

class FeatureDetector {
 public:
  FeatureDetector(const DetectorConfig& config, int width, int height);

  // `occupied_px`: level-0 pixels of features already tracked; their cells get nothing new.
  std::vector<Feature> Detect(const ImagePyramid& pyramid,
                              const std::vector<Eigen::Vector2d>& occupied_px) const;

  int CellIndex(const Eigen::Vector2d& uv_px) const;
  int num_cells() const { return grid_cols_ * grid_rows_; }

 private:
  void DetectCorners(const ImagePyramid& pyramid, const std::vector<bool>& occupied,
                     std::vector<Feature>* best) const;
  void DetectEdgelets(const cv::Mat& level1, const std::vector<bool>& occupied,
                      std::vector<Feature>* best) const;
  bool InsideBorder(const Eigen::Vector2d& uv_px) const;

  DetectorConfig config_;
  int width_, height_;
  int grid_cols_, grid_rows_;
};

}  // namespace perch::frontend
