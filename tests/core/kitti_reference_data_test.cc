// Reproduces evo's published numbers on KITTI odometry sequence 00 (ORB-SLAM estimate),
// the check that perch's metrics mean what evo's mean.

#include <gtest/gtest.h>

#include "core/trajectory_alignment.h"
#include "core/trajectory_io.h"
#include "core/trajectory_metrics.h"
#include "tests/support/test_data.h"

namespace perch::core {
namespace {

void ExpectRelativelyNear(double actual, double expected, double relative, const char* what) {
  EXPECT_NEAR(actual, expected, relative * expected) << what;
}

MatchedTrajectories LoadKitti00(const std::filesystem::path& dir) {
  const LoadedTrajectory gt = ReadTrajectory(dir / "KITTI_00_gt.txt");
  const LoadedTrajectory est = ReadTrajectory(dir / "KITTI_00_ORB.txt");
  EXPECT_EQ(gt.format, TrajectoryFormat::kKitti);
  EXPECT_FALSE(gt.has_timestamps);
  return AssociateByIndex(gt.poses, est.poses);
}

TEST(KittiReferenceDataTest, AbsoluteTranslationErrorAfterSe3AlignmentMatchesEvo) {
  PERCH_REQUIRE_SHARED_DATA(dir, "trajectories/kitti00");
  MatchedTrajectories matched = LoadKitti00(dir);
  ASSERT_EQ(matched.estimate.size(), 4541u);
  const AlignmentResult alignment = EstimateAlignment(matched, {AlignmentMode::kSE3, 0});
  EXPECT_EQ(alignment.num_pairs, 4541u);
  matched.estimate = ApplyAlignment(alignment, matched.estimate);
  const ErrorStats stats = ComputeAbsoluteErrors(matched, true).translation;
  // Only positions enter here, so perch and evo agree to rounding (about 1e-13).
  ExpectRelativelyNear(stats.rmse, 1.3034497145650266, 1e-9, "rmse");
  ExpectRelativelyNear(stats.mean, 1.1569971285389768, 1e-9, "mean");
  ExpectRelativelyNear(stats.median, 1.065624769555848, 1e-9, "median");
  ExpectRelativelyNear(stats.max, 3.587949120678954, 1e-9, "max");
  ExpectRelativelyNear(stats.min, 0.06931322021483087, 1e-9, "min");
}

TEST(KittiReferenceDataTest, RelativeTranslationErrorOver10MetresMatchesEvo) {
  PERCH_REQUIRE_SHARED_DATA(dir, "trajectories/kitti00");
  const MatchedTrajectories matched = LoadKitti00(dir);
  const RpeOptions options{10.0, DeltaUnit::kMeters, false, 0.1};
  const RelativeErrors rpe = ComputeRelativeErrors(matched, options);
  // evo picks the pairs on the estimate's path: 353 pairs (356 on the ground truth's).
  EXPECT_EQ(rpe.pairs.size(), 353u);
  const ErrorStats& stats = rpe.translation;
  // The ground-truth rotations are printed with 7 digits, so they are orthonormal only to
  // about 5e-8. evo uses the raw matrices (R^T as the inverse); perch projects them onto
  // SO(3), which moves each 10 m relative translation by up to about 3e-7 m. The median,
  // a single error of 0.14 m, therefore agrees to 2e-6 and the averages to 3e-7.
  ExpectRelativelyNear(stats.rmse, 0.22626134329310163, 1e-6, "rmse");
  ExpectRelativelyNear(stats.mean, 0.16901737200653275, 1e-6, "mean");
  ExpectRelativelyNear(stats.median, 0.13848432516645606, 3e-6, "median");
  ExpectRelativelyNear(stats.max, 1.2722090778658726, 1e-6, "max");
}

}  // namespace
}  // namespace perch::core
