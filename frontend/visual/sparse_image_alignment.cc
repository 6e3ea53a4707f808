#include "frontend/visual/sparse_image_alignment.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/lie.h"
#include "frontend/visual/robust_weight.h"

namespace perch::frontend {
namespace {

// 1.4826 x median |r| estimates the standard deviation of Gaussian residuals.
constexpr double kMadToSigma = 1.4826;

double MedianAbs(std::vector<float> values) {
  if (values.empty()) return 0.0;
  for (float& v : values) v = std::abs(v);
  auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

}  // namespace

SparseImageAlignment::SparseImageAlignment(const SparseAlignmentConfig& config,
                                           const StereoCamera& camera)
    : config_(config), camera_(camera) {
  const int n = config.patch_size_px;
  const float centre = 0.5f * static_cast<float>(n - 1);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) offsets_.emplace_back(x - centre, y - centre);
  }
}

SparseImageAlignment::LevelPatches SparseImageAlignment::PrecomputeLevel(
    const cv::Mat& ref, int level, const std::vector<Eigen::Vector3d>& p_ref) const {
  const size_t n = offsets_.size();
  const double half = 0.5 * config_.patch_size_px;
  LevelPatches patches;
  patches.valid.assign(p_ref.size(), false);
  patches.intensity.resize(p_ref.size() * n);
  patches.jacobians.resize(p_ref.size() * n);
  for (size_t i = 0; i < p_ref.size(); ++i) {
    const Eigen::Vector3d& p = p_ref[i];
    if (p.z() <= 0.0) continue;
    const Eigen::Vector2d uv = ToLevel(camera_.Project(p), level);
    if (!IsInside(ref, uv.x(), uv.y(), half + 1.0)) continue;
    patches.valid[i] = true;
    // d(level pixel)/d(xi) at the reference: 2^-L dpi/dp [I, -Hat(p)].
    Eigen::Matrix<double, 2, 6> d_uv_d_xi;
    d_uv_d_xi.leftCols<3>() = camera_.ProjectJacobian(p);
    d_uv_d_xi.rightCols<3>() = -d_uv_d_xi.leftCols<3>() * core::Hat(p);
    d_uv_d_xi *= LevelScale(level);
    for (size_t k = 0; k < n; ++k) {
      const float x = static_cast<float>(uv.x()) + offsets_[k].x();
      const float y = static_cast<float>(uv.y()) + offsets_[k].y();
      const double gx = 0.5 * (Bilinear(ref, x + 1.0f, y) - Bilinear(ref, x - 1.0f, y));
      const double gy = 0.5 * (Bilinear(ref, x, y + 1.0f) - Bilinear(ref, x, y - 1.0f));
      patches.intensity[i * n + k] = Bilinear(ref, x, y);
      patches.jacobians[i * n + k] = (gx * d_uv_d_xi.row(0) + gy * d_uv_d_xi.row(1)).transpose();
    }
  }
  return patches;
}

SparseImageAlignment::Evaluation SparseImageAlignment::Evaluate(
    const cv::Mat& cur, int level, const LevelPatches& patches,
    const std::vector<Eigen::Vector3d>& p_ref, const core::SE3d& T_cur_ref) const {
  const size_t n = offsets_.size();
  const double half = 0.5 * config_.patch_size_px;
  Evaluation evaluation;
  evaluation.residuals.reserve(p_ref.size() * n);
  evaluation.pixels.reserve(p_ref.size() * n);
  for (size_t i = 0; i < p_ref.size(); ++i) {
    if (!patches.valid[i]) continue;
    const Eigen::Vector3d p_cur = T_cur_ref * p_ref[i];
    if (p_cur.z() <= 0.0) continue;
    const Eigen::Vector2d uv = ToLevel(camera_.Project(p_cur), level);
    if (!IsInside(cur, uv.x(), uv.y(), half)) continue;
    ++evaluation.points;
    for (size_t k = 0; k < n; ++k) {
      const float value = Bilinear(cur, static_cast<float>(uv.x()) + offsets_[k].x(),
                                   static_cast<float>(uv.y()) + offsets_[k].y());
      evaluation.residuals.push_back(value - patches.intensity[i * n + k]);
      evaluation.pixels.push_back(static_cast<uint32_t>(i * n + k));
    }
  }
  return evaluation;
}

double SparseImageAlignment::MeanCost(const Evaluation& evaluation, double scale) const {
  double cost = 0.0;
  for (const float r : evaluation.residuals) cost += RobustCost(config_.robust, r / scale);
  return cost / static_cast<double>(evaluation.residuals.size());
}

SparseImageAlignment::Jacobian SparseImageAlignment::Step(const Evaluation& evaluation,
                                                          const LevelPatches& patches,
                                                          double scale) const {
  // The IRLS normal equations H = sum w J J^T, g = sum w r J as one matrix product over
  // the sqrt(w)-scaled Jacobians: a per-pixel 6x6 rank update took 3x as long.
  const Eigen::Index m = static_cast<Eigen::Index>(evaluation.residuals.size());
  Eigen::Matrix<double, 6, Eigen::Dynamic> scaled(6, m);
  Eigen::VectorXd scaled_residuals(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    const double r = evaluation.residuals[static_cast<size_t>(j)];
    const double sqrt_w = std::sqrt(RobustWeight(config_.robust, r / scale));
    scaled.col(j) = sqrt_w * patches.jacobians[evaluation.pixels[static_cast<size_t>(j)]];
    scaled_residuals(j) = sqrt_w * r;
  }
  const Eigen::Matrix<double, 6, 6> H = scaled * scaled.transpose();
  const Jacobian g = scaled * scaled_residuals;
  return H.ldlt().solve(g);
}

bool SparseImageAlignment::AlignLevel(const ImagePyramid& ref, const ImagePyramid& cur, int level,
                                      const std::vector<Eigen::Vector3d>& p_ref,
                                      core::SE3d* T_cur_ref, SparseAlignmentResult* result) const {
  const LevelPatches patches = PrecomputeLevel(ref[level], level, p_ref);
  core::SE3d T_previous = *T_cur_ref;
  double previous_cost = std::numeric_limits<double>::infinity();
  double previous_scale = 0.0;
  for (int iteration = 0; iteration < config_.max_iterations; ++iteration) {
    const Evaluation evaluation = Evaluate(cur[level], level, patches, p_ref, *T_cur_ref);
    if (evaluation.points < config_.min_points) {
      *T_cur_ref = T_previous;
      return false;
    }
    if (iteration > 0 && MeanCost(evaluation, previous_scale) > previous_cost) {
      *T_cur_ref = T_previous;  // the last step made things worse
      break;
    }
    const double scale =
        std::max(config_.min_residual_scale, kMadToSigma * MedianAbs(evaluation.residuals));
    previous_cost = MeanCost(evaluation, scale);
    previous_scale = scale;
    result->num_points = evaluation.points;
    double abs_sum = 0.0;
    for (const float r : evaluation.residuals) abs_sum += std::abs(r);
    result->mean_abs_residual = abs_sum / static_cast<double>(evaluation.residuals.size());
    const core::Vector6d dxi = Step(evaluation, patches, scale);
    if (!dxi.allFinite()) return false;
    T_previous = *T_cur_ref;
    *T_cur_ref = *T_cur_ref * core::ExpSE3(-dxi);
    ++result->iterations;
    if (dxi.norm() < config_.min_update_norm) break;
  }
  return true;
}

SparseAlignmentResult SparseImageAlignment::Align(const ImagePyramid& ref, const ImagePyramid& cur,
                                                  const std::vector<Eigen::Vector3d>& p_ref,
                                                  core::SE3d* T_cur_ref) const {
  SparseAlignmentResult result;
  const int coarsest = std::min<int>(config_.coarsest_level, static_cast<int>(ref.size()) - 1);
  const int finest = std::min(config_.finest_level, coarsest);
  for (int level = coarsest; level >= finest; --level) {
    if (!AlignLevel(ref, cur, level, p_ref, T_cur_ref, &result)) return result;
  }
  result.converged = true;
  return result;
}

}  // namespace perch::frontend
