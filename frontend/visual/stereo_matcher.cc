#include "frontend/visual/stereo_matcher.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "frontend/visual/patch_alignment.h"

namespace perch::frontend {
namespace {

// A mean-free patch with its norm, ready for ZNCC.
struct Patch {
  std::vector<float> values;
  double norm = 0.0;
};

bool SamplePatch(const cv::Mat& image, double x, double y, int h, Patch* patch) {
  if (!IsInside(image, x, y, h)) return false;
  const int n = 2 * h + 1;
  patch->values.resize(n * n);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const float v = Bilinear(image, static_cast<float>(x + j - h), static_cast<float>(y + i - h));
      patch->values[i * n + j] = v;
      sum += v;
    }
  }
  const float mean = static_cast<float>(sum / (n * n));
  double sq = 0.0;
  for (float& v : patch->values) {
    v -= mean;
    sq += v * v;
  }
  patch->norm = std::sqrt(sq);
  return patch->norm > 1e-3 * n * n;  // a flat patch matches anything
}

// ZNCC of `tmpl` against the patches of `target` centred at (x + sign d, y) for integer d in
// [d_lo, d_hi]; scores[d - d_lo], -1 where a patch would leave the image. The rows are
// sampled once as a strip, so each candidate only reads floats.
std::vector<double> RowScores(const Patch& tmpl, const cv::Mat& target, double x, double y,
                              int sign, int d_lo, int d_hi, int h) {
  const int n = 2 * h + 1;
  const int count = d_hi - d_lo + 1;
  std::vector<double> scores(static_cast<size_t>(std::max(count, 0)), -1.0);
  if (count <= 0 || y - h < 0.0 || y + h >= target.rows - 1) return scores;
  // Strip columns start at the leftmost candidate's left edge.
  const double x0 = (sign < 0 ? x - d_hi : x + d_lo) - h;
  const int width = count + n - 1;
  std::vector<float> strip(static_cast<size_t>(n * width), 0.0f);
  std::vector<bool> column_ok(static_cast<size_t>(width), false);
  for (int j = 0; j < width; ++j) {
    const double xs = x0 + j;
    if (xs < 0.0 || xs >= target.cols - 1) continue;
    column_ok[j] = true;
    for (int i = 0; i < n; ++i) {
      strip[i * width + j] =
          Bilinear(target, static_cast<float>(xs), static_cast<float>(y + i - h));
    }
  }
  for (int c = 0; c < count; ++c) {
    if (!column_ok[c] || !column_ok[c + n - 1]) continue;
    double sum = 0.0, sum_sq = 0.0, cross = 0.0;
    for (int i = 0; i < n; ++i) {
      const float* row = &strip[i * width + c];
      const float* t = &tmpl.values[i * n];
      for (int j = 0; j < n; ++j) {
        sum += row[j];
        sum_sq += row[j] * row[j];
        cross += t[j] * row[j];
      }
    }
    const double var = sum_sq - sum * sum / (n * n);
    if (var <= 1e-6) continue;
    // sum(t) = 0, so sum(t (r - mean r)) = sum(t r).
    const int d = sign < 0 ? d_hi - c : d_lo + c;
    scores[d - d_lo] = cross / (tmpl.norm * std::sqrt(var));
  }
  return scores;
}

struct Peak {
  int index = -1;
  double best = -1.0;
  double second = -1.0;  // best score more than 2 candidates away
};

Peak FindPeak(const std::vector<double>& scores) {
  Peak peak;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (scores[i] > peak.best) {
      peak.best = scores[i];
      peak.index = static_cast<int>(i);
    }
  }
  for (size_t i = 0; i < scores.size(); ++i) {
    if (std::abs(static_cast<int>(i) - peak.index) > 2)
      peak.second = std::max(peak.second, scores[i]);
  }
  return peak;
}

// Level-0 disparity of the template at tmpl_uv in tmpl_image, searched in target around
// `centre` +- radius, refined by a parabola through the peak; false when the peak sits on the
// window's edge or below min_zncc.
bool RefineDisparity(const cv::Mat& tmpl_image, const Eigen::Vector2d& tmpl_uv,
                     const cv::Mat& target, int sign, int centre, int radius, int h,
                     double min_zncc, StereoMatch* match) {
  Patch tmpl;
  if (!SamplePatch(tmpl_image, tmpl_uv.x(), tmpl_uv.y(), h, &tmpl)) return false;
  const int d_lo = centre - radius;
  const std::vector<double> scores =
      RowScores(tmpl, target, tmpl_uv.x(), tmpl_uv.y(), sign, d_lo, centre + radius, h);
  const Peak peak = FindPeak(scores);
  if (peak.index <= 0 || peak.index + 1 >= static_cast<int>(scores.size())) return false;
  if (peak.best < min_zncc) return false;
  const double s_minus = scores[peak.index - 1];
  const double s_plus = scores[peak.index + 1];
  const double curvature = s_minus - 2.0 * peak.best + s_plus;
  const double offset =
      curvature < 0.0 ? std::clamp(0.5 * (s_minus - s_plus) / curvature, -0.5, 0.5) : 0.0;
  match->disparity_px = d_lo + peak.index + offset;
  match->zncc = peak.best;
  return true;
}

}  // namespace

bool StereoMatcher::AlignAlongRow(const cv::Mat& left, const cv::Mat& right,
                                  const Eigen::Vector2d& uv_left, StereoMatch* match) const {
  const int n = 2 * config_.patch_half_px + 1;
  const int m = n + 2;  // with the border the gradients need
  if (!IsInside(left, uv_left.x(), uv_left.y(), 0.5 * (m - 1))) return false;
  std::vector<float> patch(static_cast<size_t>(m * m));
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      patch[i * m + j] = Bilinear(left, static_cast<float>(uv_left.x() + j - 0.5 * (m - 1)),
                                  static_cast<float>(uv_left.y() + i - 0.5 * (m - 1)));
    }
  }
  Eigen::Vector2d uv_right(uv_left.x() - match->disparity_px, uv_left.y());
  const PatchAlignmentResult result =
      AlignPatch1D(right, patch, n, Eigen::Vector2d::UnitX(), {10, 0.01}, &uv_right);
  const double disparity = uv_left.x() - uv_right.x();
  if (!result.converged || std::abs(disparity - match->disparity_px) > 1.0) return false;
  match->disparity_px = disparity;
  return true;
}

StereoMatcher::StereoMatcher(const StereoMatchingConfig& config, const StereoCamera& camera)
    : config_(config),
      min_disparity_px_(camera.DisparityFromDepth(config.max_depth_m)),
      max_disparity_px_(camera.DisparityFromDepth(config.min_depth_m)) {}

bool StereoMatcher::ConsistentBack(const ImagePyramid& left, const ImagePyramid& right,
                                   const Eigen::Vector2d& uv_left, int level,
                                   const StereoMatch& match, bool full_search) const {
  const int h = config_.patch_half_px;
  const double scale = LevelScale(level);
  const Eigen::Vector2d uv_right =
      ToLevel(uv_left, level) - Eigen::Vector2d(match.disparity_px * scale, 0.0);
  int centre = static_cast<int>(std::lround(match.disparity_px * scale));
  if (full_search) {
    // The coarse search from the right, as from the left.
    const int coarse = level + 1;
    const double coarse_scale = LevelScale(coarse);
    const int d_lo = std::max(0, static_cast<int>(std::floor(coarse_scale * min_disparity_px_)));
    const int d_hi = static_cast<int>(std::ceil(coarse_scale * max_disparity_px_));
    const Eigen::Vector2d uv_coarse = ToLevel(FromLevel(uv_right, level), coarse);
    Patch tmpl;
    if (!SamplePatch(right[coarse], uv_coarse.x(), uv_coarse.y(), h, &tmpl)) return false;
    const Peak back =
        FindPeak(RowScores(tmpl, left[coarse], uv_coarse.x(), uv_coarse.y(), +1, d_lo, d_hi, h));
    if (back.index < 0) return false;
    centre = 2 * (d_lo + back.index);
  }
  StereoMatch returned;
  return RefineDisparity(right[level], uv_right, left[level], +1, centre, 3, h, config_.min_zncc,
                         &returned) &&
         std::abs(returned.disparity_px / scale - match.disparity_px) <=
             config_.max_left_right_px * (1 << level);
}

bool StereoMatcher::Match(const ImagePyramid& left, const ImagePyramid& right,
                          const Eigen::Vector2d& uv_left, int level, StereoMatch* match) const {
  const int h = config_.patch_half_px;
  const int coarse = level + 1;
  const double coarse_scale = LevelScale(coarse);
  const int d_lo = std::max(0, static_cast<int>(std::floor(coarse_scale * min_disparity_px_)));
  const int d_hi = static_cast<int>(std::ceil(coarse_scale * max_disparity_px_));
  // Coarse search one level up, where the patch sees twice the context.
  const Eigen::Vector2d uv_coarse = ToLevel(uv_left, coarse);
  Patch tmpl;
  if (!SamplePatch(left[coarse], uv_coarse.x(), uv_coarse.y(), h, &tmpl)) return false;
  const Peak peak =
      FindPeak(RowScores(tmpl, right[coarse], uv_coarse.x(), uv_coarse.y(), -1, d_lo, d_hi, h));
  if (peak.index < 0 || peak.best < config_.min_zncc ||
      peak.second > peak.best - config_.uniqueness_margin) {
    return false;
  }
  const Eigen::Vector2d uv_level = ToLevel(uv_left, level);
  StereoMatch found;
  if (!RefineDisparity(left[level], uv_level, right[level], -1, 2 * (d_lo + peak.index), 3, h,
                       config_.min_zncc, &found) ||
      !AlignAlongRow(left[level], right[level], uv_level, &found)) {
    return false;
  }
  found.disparity_px *= 1 << level;
  found.level = level;
  if (found.disparity_px < min_disparity_px_ || found.disparity_px > max_disparity_px_ ||
      !ConsistentBack(left, right, uv_left, level, found, /*full_search=*/true)) {
    return false;
  }
  *match = found;
  return true;
}

bool StereoMatcher::MatchNear(const ImagePyramid& left, const ImagePyramid& right,
                              const Eigen::Vector2d& uv_left, double predicted_disparity_px,
                              int level, StereoMatch* match) const {
  const int h = config_.patch_half_px;
  const double scale = LevelScale(level);
  const int radius = std::max(2, static_cast<int>(std::ceil(config_.prior_search_px * scale)));
  const Eigen::Vector2d uv_level = ToLevel(uv_left, level);
  StereoMatch found;
  if (!RefineDisparity(left[level], uv_level, right[level], -1,
                       static_cast<int>(std::lround(predicted_disparity_px * scale)), radius, h,
                       config_.min_zncc, &found) ||
      !AlignAlongRow(left[level], right[level], uv_level, &found)) {
    return false;
  }
  found.disparity_px *= 1 << level;
  found.level = level;
  if (!(found.disparity_px > 0.0) ||
      !ConsistentBack(left, right, uv_left, level, found, /*full_search=*/false)) {
    return false;
  }
  *match = found;
  return true;
}

}  // namespace perch::frontend
