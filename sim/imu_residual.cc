#include "sim/imu_residual.h"

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/euroc_streams.h"
#include "core/time.h"
#include "sim/trajectory.h"
#include "sim/uniform_bspline.h"

namespace perch::sim {
namespace {

// Position xyz, then the quaternion w x y z.
constexpr int kChannels = 7;
using Channels = Eigen::Matrix<double, kChannels, 1>;

// Weight of the second-difference penalty against one unit-weight sample; small enough not
// to bend a well-sampled fit, large enough to fix control points that no sample reaches.
constexpr double kSmoothingWeight = 1e-6;
// Knot spacings left out at either end of the ground truth.
constexpr double kMarginKnots = 3.0;

// Least-squares uniform quintic B-spline through (t_s[k], values[k]), t_s sorted, with
// segment 0 starting at t_s.front() (so knot 0 lies 5 spacings before it).
class SmoothingSpline {
 public:
  SmoothingSpline(const std::vector<double>& t_s, const std::vector<Channels>& values,
                  double knot_spacing_s)
      : origin_s_(t_s.front() - 5.0 * knot_spacing_s), knot_spacing_s_(knot_spacing_s) {
    int first = 0;
    double u = 0.0;
    Segment(t_s.back(), &first, &u);
    const int count = first + kQuinticOrder;
    std::vector<Eigen::Triplet<double>> normal;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(count, kChannels);
    for (size_t k = 0; k < t_s.size(); ++k) {
      Segment(t_s[k], &first, &u);
      const auto w = QuinticBasisWeights(u, 0, knot_spacing_s);
      for (int i = 0; i < kQuinticOrder; ++i) {
        rhs.row(first + i) += w[i] * values[k].transpose();
        for (int j = 0; j < kQuinticOrder; ++j)
          normal.emplace_back(first + i, first + j, w[i] * w[j]);
      }
    }
    constexpr std::array<double, 3> kSecondDifference = {1.0, -2.0, 1.0};
    for (int c = 0; c + 2 < count; ++c) {
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          normal.emplace_back(c + i, c + j,
                              kSmoothingWeight * kSecondDifference[i] * kSecondDifference[j]);
        }
      }
    }
    Eigen::SparseMatrix<double> A(count, count);
    A.setFromTriplets(normal.begin(), normal.end());  // sums duplicates
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
    if (solver.info() != Eigen::Success) {
      throw core::DegenerateInputError("IMU residual: the ground-truth spline fit failed");
    }
    control_ = solver.solve(rhs);
  }

  // Value, first and second derivative at t_s (within the fitted span).
  std::array<Channels, 3> At(double t_s) const {
    int first = 0;
    double u = 0.0;
    Segment(t_s, &first, &u);
    std::array<Channels, 3> out;
    for (int n = 0; n < 3; ++n) {
      const auto w = QuinticBasisWeights(u, n, knot_spacing_s_);
      out[n].setZero();
      for (int i = 0; i < kQuinticOrder; ++i) out[n] += w[i] * control_.row(first + i).transpose();
    }
    return out;
  }

 private:
  // First control point of t_s's segment and the local parameter u in [0, 1).
  void Segment(double t_s, int* first, double* u) const {
    const double s = (t_s - origin_s_) / knot_spacing_s_;
    const double j = std::floor(s);
    *u = s - j;
    *first = static_cast<int>(j) - (kQuinticOrder - 1);
  }

  double origin_s_;
  double knot_spacing_s_;
  Eigen::MatrixXd control_;  // one row per control point
};

// What an ideal IMU reads on the fitted motion at t_s: gyro, accel.
std::pair<Eigen::Vector3d, Eigen::Vector3d> IdealReading(const SmoothingSpline& spline,
                                                         double t_s) {
  const std::array<Channels, 3> fit = spline.At(t_s);
  const Eigen::Vector4d q_raw = fit[0].tail<4>();
  const Eigen::Vector4d dq_raw = fit[1].tail<4>();
  const double norm = q_raw.norm();
  const Eigen::Vector4d q_unit = q_raw / norm;
  const Eigen::Vector4d dq_unit = (dq_raw - q_unit * q_unit.dot(dq_raw)) / norm;
  const Eigen::Quaterniond q(q_unit[0], q_unit[1], q_unit[2], q_unit[3]);
  const Eigen::Quaterniond dq(dq_unit[0], dq_unit[1], dq_unit[2], dq_unit[3]);
  const Eigen::Vector3d omega_body = 2.0 * (q.conjugate() * dq).vec();
  const Eigen::Vector3d a_world = fit[2].head<3>();
  const Eigen::Vector3d accel =
      q.toRotationMatrix().transpose() * (a_world + Eigen::Vector3d(0.0, 0.0, kGravity));
  return {omega_body, accel};
}

// Ground-truth biases at t_ns, linear between the states around it; `index` walks forward
// with increasing t_ns.
std::pair<Eigen::Vector3d, Eigen::Vector3d> Biases(const std::vector<core::GroundTruthState>& truth,
                                                   int64_t t_ns, size_t* index) {
  while (*index + 2 < truth.size() && truth[*index + 1].t_ns <= t_ns) ++*index;
  const core::GroundTruthState& a = truth[*index];
  const core::GroundTruthState& b = truth[*index + 1];
  const double alpha = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  return {a.gyro_bias + alpha * (b.gyro_bias - a.gyro_bias),
          a.accel_bias + alpha * (b.accel_bias - a.accel_bias)};
}

std::string Fixed(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f", value);
  return text;
}

std::string Number(double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  return std::string(text, result.ptr);
}

std::filesystem::path Mav0Dir(const std::filesystem::path& dir) {
  return std::filesystem::is_directory(dir / "mav0") ? dir / "mav0" : dir;
}

}  // namespace

std::vector<core::ImuSample> ComputeImuResidual(const std::vector<core::ImuSample>& imu,
                                                const std::vector<core::GroundTruthState>& truth,
                                                const ImuResidualOptions& options) {
  const double h = options.knot_spacing_s;
  if (!(h > 0.0)) {
    throw core::DegenerateInputError("IMU residual: knot_spacing_s must be positive (got " +
                                     Number(h) + ")");
  }
  for (const core::GroundTruthState& state : truth) {
    if (!state.has_rotation || !state.has_velocity_and_biases) {
      throw core::DegenerateInputError(
          "IMU residual: the ground truth needs rotations and biases "
          "(EuRoC's state_groundtruth_estimate0)");
    }
  }
  const double span_s =
      truth.size() < 2 ? 0.0 : core::NsToSeconds(truth.back().t_ns - truth.front().t_ns);
  if (span_s < (2.0 * kMarginKnots + 2.0) * h) {
    throw core::DegenerateInputError("IMU residual: the ground truth spans " + Fixed(span_s) +
                                     " s, less than " + Fixed((2.0 * kMarginKnots + 2.0) * h) +
                                     " s (8 knot spacings)");
  }
  // Times from the first state keep the fit's arithmetic well scaled.
  const int64_t t0_ns = truth.front().t_ns;
  std::vector<double> t_s;
  std::vector<Channels> values;
  Eigen::Quaterniond last = truth.front().T_world_body.quaternion();
  for (const core::GroundTruthState& state : truth) {
    Eigen::Quaterniond q = state.T_world_body.quaternion();
    if (q.dot(last) < 0.0) q.coeffs() = -q.coeffs();  // continuous signs
    last = q;
    Channels value;
    value << state.T_world_body.translation(), q.w(), q.x(), q.y(), q.z();
    t_s.push_back(core::NsToSeconds(state.t_ns - t0_ns));
    values.push_back(value);
  }
  const SmoothingSpline spline(t_s, values, h);

  const int64_t margin_ns = core::SecondsToNs(kMarginKnots * h);
  std::vector<core::ImuSample> residual;
  size_t index = 0;
  for (const core::ImuSample& sample : imu) {
    if (sample.t_ns < t0_ns + margin_ns || sample.t_ns > truth.back().t_ns - margin_ns) continue;
    const auto [gyro, accel] = IdealReading(spline, core::NsToSeconds(sample.t_ns - t0_ns));
    const auto [gyro_bias, accel_bias] = Biases(truth, sample.t_ns, &index);
    core::ImuSample r;
    r.t_ns = sample.t_ns;
    r.gyro = sample.gyro - gyro - gyro_bias;
    r.accel = sample.accel - accel - accel_bias;
    residual.push_back(r);
  }
  if (residual.size() < 2) {
    throw core::DegenerateInputError(
        "IMU residual: fewer than 2 IMU samples inside the ground truth's span");
  }
  return residual;
}

std::vector<core::ImuSample> ComputeEurocImuResidual(const std::filesystem::path& dir,
                                                     const ImuResidualOptions& options) {
  const std::filesystem::path mav0 = Mav0Dir(dir);
  const std::filesystem::path truth_csv = mav0 / "state_groundtruth_estimate0" / "data.csv";
  if (!std::filesystem::is_regular_file(truth_csv)) {
    throw core::InputError(truth_csv.string() +
                           ": missing; the IMU residual needs EuRoC's ground-truth state estimate");
  }
  core::ImuCsvReader imu_reader(mav0 / "imu0" / "data.csv");
  std::vector<core::ImuSample> imu;
  core::ImuSample sample;
  while (imu_reader.Next(&sample)) imu.push_back(sample);
  imu_reader.rejects().Enforce(0.0, true);
  core::GroundTruthCsvReader truth_reader(truth_csv);
  std::vector<core::GroundTruthState> truth;
  core::GroundTruthState state;
  while (truth_reader.Next(&state)) truth.push_back(state);
  truth_reader.rejects().Enforce(0.0, true);
  try {
    return ComputeImuResidual(imu, truth, options);
  } catch (const core::DegenerateInputError& e) {
    throw core::InputError(mav0.string() + ": " + e.what());
  }
}

void WriteImuResidual(const std::filesystem::path& csv,
                      const std::vector<core::ImuSample>& residual) {
  core::AtomicFileWriter file(csv);
  file.stream() << "#timestamp [ns],r_w_x [rad s^-1],r_w_y [rad s^-1],r_w_z [rad s^-1],"
                   "r_a_x [m s^-2],r_a_y [m s^-2],r_a_z [m s^-2]\n";
  std::string line;
  for (const core::ImuSample& r : residual) {
    line = std::to_string(r.t_ns);
    for (const double value :
         {r.gyro.x(), r.gyro.y(), r.gyro.z(), r.accel.x(), r.accel.y(), r.accel.z()}) {
      line += ',' + Number(value);
    }
    file.stream() << line << '\n';
  }
  file.Commit();
}

std::vector<core::ImuSample> ReadImuResidual(const std::filesystem::path& csv) {
  core::ImuCsvReader reader(csv);
  std::vector<core::ImuSample> residual;
  core::ImuSample sample;
  while (reader.Next(&sample)) residual.push_back(sample);
  reader.rejects().Enforce(0.0, true);
  if (residual.size() < 2) {
    throw core::InputError(csv.string() + ": an IMU residual needs at least 2 rows (got " +
                           std::to_string(residual.size()) + ")");
  }
  return residual;
}

std::vector<core::ImuSample> LoadImuResidual(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) return ComputeEurocImuResidual(path);
  if (std::filesystem::is_regular_file(path)) return ReadImuResidual(path);
  throw core::InputError(path.string() +
                         ": no such file or folder (an IMU residual CSV or an EuRoC dataset)");
}

void AddImuResidual(const std::vector<core::ImuSample>& residual, size_t first,
                    std::vector<core::ImuSample>* samples) {
  for (size_t k = 0; k < samples->size(); ++k) {
    const core::ImuSample& r = residual[(first + k) % residual.size()];
    (*samples)[k].gyro += r.gyro;
    (*samples)[k].accel += r.accel;
  }
}

}  // namespace perch::sim
