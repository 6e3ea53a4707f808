#include "frontend/visual/patch_alignment.h"

#include <Eigen/Cholesky>
#include <cmath>

#include "frontend/visual/image_pyramid.h"

namespace perch::frontend {
namespace {

// The template (interior of the bordered patch), its mean-free values and gradients.
struct Template {
  std::vector<float> centred, gx, gy;
  float mean = 0.0f;
};

Template MakeTemplate(const std::vector<float>& patch, int n) {
  const int m = n + 2;
  Template t;
  t.centred.resize(n * n);
  t.gx.resize(n * n);
  t.gy.resize(n * n);
  double sum = 0.0;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const int p = (y + 1) * m + (x + 1);
      const int k = y * n + x;
      t.centred[k] = patch[p];
      t.gx[k] = 0.5f * (patch[p + 1] - patch[p - 1]);
      t.gy[k] = 0.5f * (patch[p + m] - patch[p - m]);
      sum += patch[p];
    }
  }
  t.mean = static_cast<float>(sum / (n * n));
  for (float& v : t.centred) v -= t.mean;
  return t;
}

double MeanAbsResidual(const cv::Mat& image, const Template& t, int n, const Eigen::Vector2d& uv,
                       double gain, double bias) {
  const float c = 0.5f * static_cast<float>(n - 1);
  double sum = 0.0;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const float value =
          Bilinear(image, static_cast<float>(uv.x()) + x - c, static_cast<float>(uv.y()) + y - c);
      sum += std::abs(value - (gain * t.centred[y * n + x] + bias));
    }
  }
  return sum / (n * n);
}

// Gauss-Newton over kGeo geometric parameters (2: the pixel, 1: the step along `direction`)
// plus gain and bias.
template <int kGeo>
PatchAlignmentResult Align(const cv::Mat& image, const std::vector<float>& patch, int n,
                           const Eigen::Vector2d& direction, const PatchAlignmentOptions& options,
                           Eigen::Vector2d* uv) {
  using Vector = Eigen::Matrix<double, kGeo + 2, 1>;
  using Matrix = Eigen::Matrix<double, kGeo + 2, kGeo + 2>;
  const Template t = MakeTemplate(patch, n);
  const double half = 0.5 * (n - 1);
  const float c = static_cast<float>(half);
  PatchAlignmentResult result;
  result.bias = t.mean;
  Eigen::Vector2d estimate = *uv;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    if (!IsInside(image, estimate.x(), estimate.y(), half)) return result;
    Matrix H = Matrix::Zero();
    Vector g = Vector::Zero();
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        const int k = y * n + x;
        const float value = Bilinear(image, static_cast<float>(estimate.x()) + x - c,
                                     static_cast<float>(estimate.y()) + y - c);
        const double e = value - (result.gain * t.centred[k] + result.bias);
        Vector J;
        if constexpr (kGeo == 2) {
          J << result.gain * t.gx[k], result.gain * t.gy[k], t.centred[k], 1.0;
        } else {
          J << result.gain * (t.gx[k] * direction.x() + t.gy[k] * direction.y()), t.centred[k], 1.0;
        }
        H.noalias() += J * J.transpose();
        g.noalias() += J * e;
      }
    }
    const Eigen::LDLT<Matrix> ldlt(H);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-9)) return result;
    const Vector delta = ldlt.solve(g);
    Eigen::Vector2d step;
    if constexpr (kGeo == 2) {
      step = delta.template head<2>();
    } else {
      step = delta(0) * direction;
    }
    estimate -= step;
    result.gain += delta(kGeo);
    result.bias += delta(kGeo + 1);
    result.iterations = iteration + 1;
    if (step.norm() < options.min_update_px) {
      result.converged = true;
      break;
    }
  }
  if (!result.converged || !(result.gain > 0.0) ||
      !IsInside(image, estimate.x(), estimate.y(), half)) {
    result.converged = false;
    return result;
  }
  result.mean_abs_residual = MeanAbsResidual(image, t, n, estimate, result.gain, result.bias);
  *uv = estimate;
  return result;
}

}  // namespace

PatchAlignmentResult AlignPatch2D(const cv::Mat& image, const std::vector<float>& patch, int n,
                                  const PatchAlignmentOptions& options, Eigen::Vector2d* uv) {
  return Align<2>(image, patch, n, Eigen::Vector2d::Zero(), options, uv);
}

PatchAlignmentResult AlignPatch1D(const cv::Mat& image, const std::vector<float>& patch, int n,
                                  const Eigen::Vector2d& direction,
                                  const PatchAlignmentOptions& options, Eigen::Vector2d* uv) {
  return Align<1>(image, patch, n, direction, options, uv);
}

Eigen::Matrix2d AffineWarp(const StereoCamera& camera, const Eigen::Vector2d& uv_ref_px,
                           int level_ref, const Eigen::Vector3d& p_ref, const core::SE3d& T_cur_ref,
                           int half_patch_px) {
  const double d = half_patch_px * static_cast<double>(1 << level_ref);
  // Points of the fronto-parallel plane through p_ref under the shifted pixels.
  auto on_plane = [&](const Eigen::Vector2d& uv) {
    const Eigen::Vector3d bearing = camera.Bearing(uv);
    return Eigen::Vector3d(bearing * (p_ref.z() / bearing.z()));
  };
  const Eigen::Vector2d uv_cur = camera.Project(T_cur_ref * p_ref);
  const Eigen::Vector2d uv_du =
      camera.Project(T_cur_ref * on_plane(uv_ref_px + Eigen::Vector2d(d, 0)));
  const Eigen::Vector2d uv_dv =
      camera.Project(T_cur_ref * on_plane(uv_ref_px + Eigen::Vector2d(0, d)));
  Eigen::Matrix2d A;
  A.col(0) = (uv_du - uv_cur) / half_patch_px;
  A.col(1) = (uv_dv - uv_cur) / half_patch_px;
  return A;
}

int SearchLevel(const Eigen::Matrix2d& A_cur_ref, int max_level) {
  double area = A_cur_ref.determinant();
  int level = 0;
  while (area > 3.0 && level < max_level) {
    area *= 0.25;
    ++level;
  }
  return level;
}

bool WarpPatch(const Eigen::Matrix2d& A_cur_ref, const cv::Mat& ref_image,
               const Eigen::Vector2d& uv_ref_level, int search_level, int size,
               std::vector<float>* patch) {
  if (!(std::abs(A_cur_ref.determinant()) > 1e-9)) return false;
  const Eigen::Matrix2d A_ref_cur = A_cur_ref.inverse();
  const double c = 0.5 * (size - 1);
  const double scale = static_cast<double>(1 << search_level);
  patch->resize(static_cast<size_t>(size * size));
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const Eigen::Vector2d uv = uv_ref_level + A_ref_cur * (Eigen::Vector2d(x - c, y - c) * scale);
      if (!IsInside(ref_image, uv.x(), uv.y(), 0.0)) return false;
      (*patch)[y * size + x] =
          Bilinear(ref_image, static_cast<float>(uv.x()), static_cast<float>(uv.y()));
    }
  }
  return true;
}

}  // namespace perch::frontend
