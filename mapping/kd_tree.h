#pragma once
// Static 3-D KD-tree for nearest-neighbour queries on a fixed cloud (registration
// correspondences and normals). Leaves hold up to kLeafSize points; inner nodes split at
// the median of their box's longest axis; queries prune subtrees by the exact squared
// distance from the query to the subtree's cell (as nanoflann does, written anew here).

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "mapping/point_cloud.h"

namespace perch::mapping {

class KdTree {
 public:
  static constexpr int kLeafSize = 8;

  // All points must be finite (callers filter with FiniteOnly; CHECKed).
  explicit KdTree(const PointCloud& points);

  size_t size() const { return points_.size(); }

  // Index (into the constructor's cloud) of the point nearest to `query` among those closer
  // than sqrt(max_distance_sq), or -1 if there is none; *distance_sq gets its squared
  // distance.
  int Nearest(const Eigen::Vector3f& query, float max_distance_sq, float* distance_sq) const;

  // Indices of the (up to) k nearest points closer than sqrt(max_distance_sq), nearest
  // first.
  void KNearest(const Eigen::Vector3f& query, int k, float max_distance_sq,
                std::vector<int>* indices) const;

 private:
  struct Node {
    int begin = 0;  // leaf: points_[begin, end)
    int end = 0;
    int left = -1;  // inner: children (-1 for a leaf)
    int right = -1;
    int axis = -1;
    float split = 0.0f;
  };
  struct Closest;
  struct Neighbours;

  // Splits (*items)[begin, end) (point, original index) at medians; returns the node.
  int Build(std::vector<std::pair<Eigen::Vector3f, int>>* items, int begin, int end);
  template <class Result>
  void Search(int node, const Eigen::Vector3f& query, Eigen::Vector3f& cell_offset,
              float cell_distance_sq, Result* best) const;

  std::vector<int> original_;  // original_[i] = index in the input of points_[i]
  PointCloud points_;          // reordered so that every leaf is contiguous
  std::vector<Node> nodes_;
};

}  // namespace perch::mapping
