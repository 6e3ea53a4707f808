// Registration on the real LiDAR scan pair of ../shared/data/icp/kitti_like_scan_pair
// (251370668.pcd target, 251371071.pcd source): from the identity guess, every method
// must recover relative.txt (T_target_source). The default config (0.1 m voxels) is the
// one tools/bench/mapping_bench.cc times.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <fstream>
#include <iostream>

#include "core/lie.h"
#include "mapping/ply_io.h"
#include "mapping/registration.h"
#include "tests/support/test_data.h"

namespace perch::mapping {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

core::SE3d ReadMatrix(const std::filesystem::path& path) {
  std::ifstream in(path);
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) in >> T(i / 4, i % 4);
  EXPECT_TRUE(in) << path;
  return core::SE3d::FromMatrix(T);
}

struct Case {
  RegistrationMethod method;
  double max_translation_error_m;
  double max_rotation_error_deg;
};

class RegistrationDataTest : public ::testing::TestWithParam<Case> {};

TEST_P(RegistrationDataTest, RecoversTheReferenceTransform) {
  PERCH_REQUIRE_SHARED_DATA(dir, "icp/kitti_like_scan_pair");
  const PointCloud target = ReadPointCloud(dir / "251370668.pcd");
  const PointCloud source = ReadPointCloud(dir / "251371071.pcd");
  ASSERT_EQ(target.size(), 69088u);
  ASSERT_EQ(source.size(), 69792u);  // the data README says 69,088 for both
  const core::SE3d T_target_source_reference = ReadMatrix(dir / "relative.txt");

  RegistrationConfig config;
  config.method = GetParam().method;
  config.Validate();
  const RegistrationResult result = RegisterClouds(target, source, core::SE3d(), config);
  ASSERT_TRUE(result.converged) << result.failure;
  const core::SE3d error = T_target_source_reference.inverse() * result.T_target_source;
  const double translation_error_m = error.translation().norm();
  const double rotation_error_deg = Eigen::AngleAxisd(error.quaternion()).angle() * kRadToDeg;
  std::cout << RegistrationMethodName(config.method) << ": error " << translation_error_m * 100
            << " cm, " << rotation_error_deg << " deg, " << result.iterations << " iterations, "
            << result.num_inliers << " inliers of " << result.num_source_points << ", rms "
            << result.rms_residual_m << " m\n";
  EXPECT_LT(translation_error_m, GetParam().max_translation_error_m);
  EXPECT_LT(rotation_error_deg, GetParam().max_rotation_error_deg);
  EXPECT_GT(result.inlier_fraction, 0.7);
  EXPECT_LT(result.rms_residual_m, 0.1);
  // An urban scan with walls in several directions constrains every direction.
  EXPECT_EQ(result.degeneracy.rank, 6);
  EXPECT_EQ(result.degeneracy.ConstrainedAxes(), "x y z roll pitch yaw");
}

// The own method meets the project's 2 cm / 0.2 deg; the PCL baselines, which end 2-3 cm
// and up to 0.4 deg away on these clouds, are held to the 5 cm / 1 deg of fast_gicp's own
// test on this pair.
INSTANTIATE_TEST_SUITE_P(Methods, RegistrationDataTest,
                         ::testing::Values(Case{RegistrationMethod::kPointToPlane, 0.02, 0.2},
                                           Case{RegistrationMethod::kPclNonLinearIcp, 0.05, 1.0},
                                           Case{RegistrationMethod::kPclGicp, 0.05, 1.0}),
                         [](const auto& info) {
                           return RegistrationMethodName(info.param.method);
                         });

}  // namespace
}  // namespace perch::mapping
