#include "mapping/kd_tree.h"

#include <glog/logging.h>

#include <algorithm>
#include <numeric>

namespace perch::mapping {

// The nearest candidate so far; `bound` is the distance a new candidate must beat.
struct KdTree::Closest {
  float bound = 0.0f;
  int index = -1;

  void Offer(float distance_sq, int i) {
    if (distance_sq >= bound) return;
    bound = distance_sq;
    index = i;
  }
};

// The best k candidates so far, sorted by distance; `bound` is the distance a new candidate
// must beat (the k-th distance once full, the search radius before).
struct KdTree::Neighbours {
  int k = 1;
  float bound = 0.0f;
  std::vector<std::pair<float, int>> sorted;

  void Offer(float distance_sq, int index) {
    if (distance_sq >= bound) return;
    auto it = std::upper_bound(sorted.begin(), sorted.end(), std::make_pair(distance_sq, index));
    sorted.insert(it, {distance_sq, index});
    if (static_cast<int>(sorted.size()) > k) sorted.pop_back();
    if (static_cast<int>(sorted.size()) == k) bound = sorted.back().first;
  }
};

KdTree::KdTree(const PointCloud& points) : original_(points.size()), points_(points) {
  for (const Eigen::Vector3f& p : points_) CHECK(IsFinite(p)) << "KdTree needs finite points";
  std::iota(original_.begin(), original_.end(), 0);
  nodes_.reserve(2 * points_.size() / kLeafSize + 1);
  if (points_.empty()) return;
  // Partition (point, index) pairs in place, so that the median selection reads memory in
  // order, then split them back into points_ and original_.
  std::vector<std::pair<Eigen::Vector3f, int>> items(points_.size());
  for (size_t i = 0; i < items.size(); ++i) items[i] = {points_[i], static_cast<int>(i)};
  Build(&items, 0, static_cast<int>(items.size()));
  for (size_t i = 0; i < items.size(); ++i) {
    points_[i] = items[i].first;
    original_[i] = items[i].second;
  }
}

int KdTree::Build(std::vector<std::pair<Eigen::Vector3f, int>>* items, int begin, int end) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  nodes_[id].begin = begin;
  nodes_[id].end = end;
  if (end - begin <= kLeafSize) return id;
  auto& all = *items;
  Eigen::Vector3f lo = all[begin].first, hi = lo;
  for (int i = begin + 1; i < end; ++i) {
    lo = lo.cwiseMin(all[i].first);
    hi = hi.cwiseMax(all[i].first);
  }
  int axis;
  (hi - lo).maxCoeff(&axis);
  const int mid = begin + (end - begin) / 2;
  std::nth_element(all.begin() + begin, all.begin() + mid, all.begin() + end,
                   [axis](const auto& a, const auto& b) { return a.first[axis] < b.first[axis]; });
  const float split = all[mid].first[axis];
  const int left = Build(items, begin, mid);
  const int right = Build(items, mid, end);
  nodes_[id].left = left;
  nodes_[id].right = right;
  nodes_[id].axis = axis;
  nodes_[id].split = split;
  return id;
}

template <class Result>
void KdTree::Search(int node_id, const Eigen::Vector3f& query, Eigen::Vector3f& cell_offset,
                    float cell_distance_sq, Result* best) const {
  const Node& node = nodes_[node_id];
  if (node.left < 0) {
    for (int i = node.begin; i < node.end; ++i) {
      best->Offer((points_[i] - query).squaredNorm(), i);
    }
    return;
  }
  const float diff = query[node.axis] - node.split;
  const int near_child = diff < 0.0f ? node.left : node.right;
  const int far_child = diff < 0.0f ? node.right : node.left;
  Search(near_child, query, cell_offset, cell_distance_sq, best);
  // The far cell is at least |diff| away along this axis; along the others the offset to
  // this node's cell still holds.
  const float old_offset = cell_offset[node.axis];
  const float far_distance_sq = cell_distance_sq - old_offset * old_offset + diff * diff;
  if (far_distance_sq < best->bound) {
    cell_offset[node.axis] = diff;
    Search(far_child, query, cell_offset, far_distance_sq, best);
    cell_offset[node.axis] = old_offset;
  }
}

int KdTree::Nearest(const Eigen::Vector3f& query, float max_distance_sq, float* distance_sq) const {
  if (points_.empty()) return -1;
  Closest best;
  best.bound = max_distance_sq;
  Eigen::Vector3f offset = Eigen::Vector3f::Zero();
  Search(0, query, offset, 0.0f, &best);
  if (best.index < 0) return -1;
  *distance_sq = best.bound;
  return original_[best.index];
}

void KdTree::KNearest(const Eigen::Vector3f& query, int k, float max_distance_sq,
                      std::vector<int>* indices) const {
  indices->clear();
  if (points_.empty() || k <= 0) return;
  Neighbours best;
  best.k = k;
  best.bound = max_distance_sq;
  best.sorted.reserve(k + 1);
  Eigen::Vector3f offset = Eigen::Vector3f::Zero();
  Search(0, query, offset, 0.0f, &best);
  for (const auto& [distance_sq, i] : best.sorted) indices->push_back(original_[i]);
}

}  // namespace perch::mapping
