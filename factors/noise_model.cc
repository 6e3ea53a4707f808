#include "factors/noise_model.h"

#include <glog/logging.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "core/error.h"

namespace perch::factors {
namespace {

constexpr double kSymmetryTolerance = 1e-9;
constexpr double kMinReciprocalCondition = 1e-14;
constexpr double kZeroEigenvalueFraction = 1e-12;

// Throws unless `matrix` is square, non-empty, finite and symmetric; `what` names it.
void RequireSymmetric(const Eigen::MatrixXd& matrix, const std::string& what) {
  if (matrix.rows() == 0 || matrix.rows() != matrix.cols()) {
    throw core::DegenerateInputError(what + " must be square and non-empty (got " +
                                     std::to_string(matrix.rows()) + "x" +
                                     std::to_string(matrix.cols()) + ")");
  }
  if (!matrix.allFinite()) throw core::DegenerateInputError(what + " has non-finite entries");
  const double scale = matrix.cwiseAbs().maxCoeff();
  if ((matrix - matrix.transpose()).cwiseAbs().maxCoeff() > kSymmetryTolerance * scale) {
    throw core::DegenerateInputError(what + " is not symmetric");
  }
}

std::string SizeName(const Eigen::MatrixXd& matrix) {
  return std::to_string(matrix.rows()) + "x" + std::to_string(matrix.cols());
}

}  // namespace

Eigen::MatrixXd SqrtInformationFromSigmas(const Eigen::VectorXd& sigmas) {
  for (Eigen::Index i = 0; i < sigmas.size(); ++i) {
    if (!(std::isfinite(sigmas(i)) && sigmas(i) > 0.0)) {
      std::ostringstream message;
      message << "sigma " << i << " must be finite and > 0 (got " << sigmas(i) << ")";
      throw core::DegenerateInputError(message.str());
    }
  }
  return sigmas.cwiseInverse().asDiagonal();
}

Eigen::MatrixXd SqrtInformationFromCovariance(const Eigen::MatrixXd& covariance) {
  RequireSymmetric(covariance, "covariance");
  const Eigen::LLT<Eigen::MatrixXd> llt(covariance);
  if (llt.info() != Eigen::Success || !(llt.rcond() > kMinReciprocalCondition)) {
    std::ostringstream message;
    message << SizeName(covariance)
            << " covariance is not positive definite (reciprocal condition number " << llt.rcond()
            << ")";
    throw core::DegenerateInputError(message.str());
  }
  const Eigen::Index n = covariance.rows();
  Eigen::MatrixXd sqrt_information = Eigen::MatrixXd::Identity(n, n);
  llt.matrixL().solveInPlace(sqrt_information);
  return sqrt_information;
}

Eigen::MatrixXd SqrtInformationFromInformation(const Eigen::MatrixXd& information) {
  RequireSymmetric(information, "information");
  const Eigen::LLT<Eigen::MatrixXd> llt(information);
  if (llt.info() == Eigen::Success && llt.rcond() > kMinReciprocalCondition) {
    return llt.matrixU();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(information);
  const Eigen::VectorXd& values = eigen.eigenvalues();  // ascending
  const double zero_below = kZeroEigenvalueFraction * std::max(values.maxCoeff(), 0.0);
  if (values.minCoeff() < -zero_below) {
    std::ostringstream message;
    message << SizeName(information) << " information has a negative eigenvalue ("
            << values.minCoeff() << ")";
    throw core::DegenerateInputError(message.str());
  }
  const Eigen::VectorXd sqrt_values =
      (values.array() > zero_below).select(values.cwiseMax(0.0).cwiseSqrt(), 0.0);
  return sqrt_values.asDiagonal() * eigen.eigenvectors().transpose();
}

double MahalanobisSquared(const Eigen::MatrixXd& covariance, const Eigen::VectorXd& error) {
  CHECK_EQ(error.size(), covariance.rows()) << "error and covariance sizes differ";
  return (SqrtInformationFromCovariance(covariance) * error).squaredNorm();
}

}  // namespace perch::factors
