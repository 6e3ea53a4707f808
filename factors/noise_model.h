#pragma once
// Gaussian noise models for factors. A factor stores a square-root information matrix S
// (S^T S = covariance^-1) and returns the whitened residual S * r, whose squared norm is the
// Mahalanobis distance r^T covariance^-1 r that Ceres minimizes.
//
// Any S with S^T S = information whitens correctly; the helpers use Cholesky factors. A
// covariance must be positive definite (a zero variance would be infinite information); an
// information matrix may be semidefinite (unobservable directions of a marginalization
// prior get zero weight). Failures throw core::DegenerateInputError naming the reason.

#include <Eigen/Core>

namespace perch::factors {

// diag(1 / sigma_i); every sigma must be finite and > 0.
Eigen::MatrixXd SqrtInformationFromSigmas(const Eigen::VectorXd& sigmas);

// S = L^-1 (lower triangular) for covariance = L L^T, so S^T S = covariance^-1 without
// forming the inverse, whose rounding would be squared. The
// covariance must be symmetric (to 1e-9 relative), finite and positive definite with a
// reciprocal condition number above 1e-14, so that S is accurate to a few digits.
Eigen::MatrixXd SqrtInformationFromCovariance(const Eigen::MatrixXd& covariance);

// S with S^T S = information for a symmetric positive semidefinite information matrix:
// from its Cholesky factor when it is positive definite, else from its eigen decomposition
// with eigenvalues below 1e-12 * the largest set to zero (and negative ones of that size,
// which are rounding, too). Throws when an eigenvalue is clearly negative or it is not
// finite or symmetric.
Eigen::MatrixXd SqrtInformationFromInformation(const Eigen::MatrixXd& information);

// error^T covariance^-1 error (squared Mahalanobis distance, NEES), by a Cholesky solve.
// Throws when the covariance is not positive definite.
double MahalanobisSquared(const Eigen::MatrixXd& covariance, const Eigen::VectorXd& error);

// S * raw for any scalar (double or ceres::Jet); sizes are checked at compile time. Zero
// entries of S are skipped and the others multiply the Jets as plain doubles, so a
// triangular or block-diagonal S costs only its nonzeros (a dense Jet product would convert
// S to Jets and cost ~10x more under autodiff).
template <typename T, int N>
Eigen::Matrix<T, N, 1> Whiten(const Eigen::Matrix<double, N, N>& sqrt_information,
                              const Eigen::Matrix<T, N, 1>& raw) {
  Eigen::Matrix<T, N, 1> whitened;
  for (int i = 0; i < N; ++i) {
    whitened(i) = T(0.0);
    for (int k = 0; k < N; ++k) {
      if (sqrt_information(i, k) != 0.0) whitened(i) += sqrt_information(i, k) * raw(k);
    }
  }
  return whitened;
}

}  // namespace perch::factors
