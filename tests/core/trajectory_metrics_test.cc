#include "core/trajectory_metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/error.h"

namespace perch::core {
namespace {

StampedPose PoseAt(int64_t t_ns, double x, double yaw_deg = 0.0) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
  return {t_ns, SE3d(q, Eigen::Vector3d(x, 0.0, 0.0))};
}

// Poses every 0.1 s along x at the given positions.
Trajectory Line(const std::vector<double>& xs) {
  Trajectory trajectory;
  for (size_t k = 0; k < xs.size(); ++k) {
    trajectory.push_back(PoseAt(static_cast<int64_t>(k) * 100'000'000, xs[k]));
  }
  return trajectory;
}

// Ground truth 1 m per pose along x; the estimate 1.1 m per pose.
MatchedTrajectories ScaledLine(size_t n) {
  std::vector<double> gt, est;
  for (size_t k = 0; k < n; ++k) {
    gt.push_back(static_cast<double>(k));
    est.push_back(1.1 * static_cast<double>(k));
  }
  return {Line(gt), Line(est)};
}

TEST(ComputeStatsTest, MatchesNumpyDefinitions) {
  const ErrorStats even = ComputeStats({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(even.count, 4u);
  EXPECT_DOUBLE_EQ(even.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(even.mean, 2.5);
  EXPECT_DOUBLE_EQ(even.median, 2.5);
  EXPECT_DOUBLE_EQ(even.std, std::sqrt(1.25));  // population std, like numpy.std
  EXPECT_EQ(even.min, 1.0);
  EXPECT_EQ(even.max, 4.0);
  EXPECT_EQ(ComputeStats({5.0, 1.0, 3.0}).median, 3.0);
  EXPECT_THROW(ComputeStats({}), DegenerateInputError);
}

// An error of 1e300 squares to inf: refused rather than printed as inf and nan.
TEST(ComputeStatsTest, RefusesNonFiniteErrors) {
  for (const std::vector<double>& errors :
       {std::vector<double>{1.0, 1e300}, std::vector<double>{1.0, std::nan("")}}) {
    try {
      ComputeStats(errors);
      FAIL() << "expected DegenerateInputError";
    } catch (const DegenerateInputError& e) {
      EXPECT_EQ(std::string(e.what()),
                "the errors are not finite: the poses are too far apart to compare");
    }
  }
}

TEST(AbsoluteErrorsTest, TranslationNormsAndRotationAnglesInDegrees) {
  MatchedTrajectories matched;
  matched.ground_truth = {PoseAt(0, 0.0), PoseAt(1, 1.0)};
  matched.estimate = {PoseAt(0, 0.5, 10.0), PoseAt(1, 3.0, -30.0)};
  const AbsoluteErrors errors = ComputeAbsoluteErrors(matched, true);
  EXPECT_EQ(errors.translation_m, (std::vector<double>{0.5, 2.0}));
  ASSERT_EQ(errors.rotation_deg.size(), 2u);
  EXPECT_NEAR(errors.rotation_deg[0], 10.0, 1e-12);
  EXPECT_NEAR(errors.rotation_deg[1], 30.0, 1e-12);
  EXPECT_DOUBLE_EQ(errors.translation.rmse, std::sqrt((0.25 + 4.0) / 2.0));
  EXPECT_TRUE(ComputeAbsoluteErrors(matched, false).rotation_deg.empty());
}

TEST(SelectRpePairsTest, FramesConsecutiveAndAllPairs) {
  const Trajectory poses = ScaledLine(7).estimate;
  EXPECT_EQ(SelectRpePairs(poses, {2.0, DeltaUnit::kFrames, false}),
            (std::vector<IndexPair>{{0, 2}, {2, 4}, {4, 6}}));
  EXPECT_EQ(SelectRpePairs(poses, {5.0, DeltaUnit::kFrames, true}),
            (std::vector<IndexPair>{{0, 5}, {1, 6}}));
  EXPECT_THROW(SelectRpePairs(poses, {1.5, DeltaUnit::kFrames, false}), DegenerateInputError);
  EXPECT_THROW(SelectRpePairs(poses, {0.0, DeltaUnit::kMeters, false}), DegenerateInputError);
}

TEST(SelectRpePairsTest, SecondsConsecutiveAndAllPairs) {
  const Trajectory poses = ScaledLine(8).estimate;  // every 0.1 s
  EXPECT_EQ(SelectRpePairs(poses, {0.25, DeltaUnit::kSeconds, false}),
            (std::vector<IndexPair>{{0, 3}, {3, 6}}));
  EXPECT_EQ(SelectRpePairs(poses, {0.3, DeltaUnit::kSeconds, true}),
            (std::vector<IndexPair>{{0, 3}, {1, 4}, {2, 5}, {3, 6}, {4, 7}}));
  // 0.25 s is 0.05 s from every available interval, outside the 10 % tolerance.
  EXPECT_TRUE(SelectRpePairs(poses, {0.25, DeltaUnit::kSeconds, true}).empty());
}

TEST(SelectRpePairsTest, MetresFollowEvoPathSemantics) {
  const Trajectory poses = Line({0.0, 0.6, 1.2, 1.8, 2.4, 3.0, 3.6});
  // The path first reaches 1 m at pose 2, then 1 m further at 4 and at 6; the stretch
  // from pose 0 to 2 is not a pair (evo's filter_pairs_by_path).
  EXPECT_EQ(SelectRpePairs(poses, {1.0, DeltaUnit::kMeters, false}),
            (std::vector<IndexPair>{{2, 4}, {4, 6}}));
  EXPECT_EQ(SelectRpePairs(poses, {1.2, DeltaUnit::kMeters, true}),
            (std::vector<IndexPair>{{0, 2}, {1, 3}, {2, 4}, {3, 5}, {4, 6}}));

  // Standing still: the first of equally near candidates wins, as numpy's argmin does.
  const Trajectory stops = Line({0.0, 0.0, 1.0, 1.0, 2.0});
  EXPECT_EQ(SelectRpePairs(stops, {1.0, DeltaUnit::kMeters, false}),
            (std::vector<IndexPair>{{2, 4}}));
  EXPECT_EQ(SelectRpePairs(stops, {1.0, DeltaUnit::kMeters, true}),
            (std::vector<IndexPair>{{0, 2}, {1, 2}, {2, 4}, {3, 4}}));
}

TEST(RelativeErrorsTest, ScaledEstimateGivesProportionalErrorsOnEstimatePairs) {
  // Pairs come from the estimate: 1.1 m steps reach 2 m every second pose.
  const MatchedTrajectories matched = ScaledLine(9);
  const RelativeErrors errors = ComputeRelativeErrors(matched, {2.0, DeltaUnit::kMeters, false});
  EXPECT_EQ(errors.pairs, (std::vector<IndexPair>{{2, 4}, {4, 6}, {6, 8}}));
  for (const double e : errors.translation_m) EXPECT_NEAR(e, 0.2, 1e-12);
  EXPECT_NEAR(errors.rotation.max, 0.0, 1e-12);
  EXPECT_THROW(ComputeRelativeErrors(matched, {100.0, DeltaUnit::kMeters, false}),
               DegenerateInputError);
}

TEST(RelativeErrorsTest, ErrorIsExpressedInTheFrameOfTheFirstPose) {
  // Both turn left by 90 deg between the poses; the estimate overshoots by 0.5 m along
  // its own forward axis, which is the world's +y axis.
  MatchedTrajectories matched;
  matched.ground_truth = {PoseAt(0, 0.0, 90.0), PoseAt(1, 0.0, 180.0)};
  matched.ground_truth[1].T_world_body.translation() = Eigen::Vector3d(0.0, 2.0, 0.0);
  matched.estimate = {PoseAt(0, 5.0, 90.0), PoseAt(1, 5.0, 170.0)};
  matched.estimate[1].T_world_body.translation() = Eigen::Vector3d(5.0, 2.5, 0.0);
  const RelativeErrors errors = ComputeRelativeErrors(matched, {1.0, DeltaUnit::kFrames, false});
  EXPECT_NEAR(errors.translation_m[0], 0.5, 1e-12);
  EXPECT_NEAR(errors.rotation_deg[0], 10.0, 1e-12);
}

TEST(DriftTest, KittiStyleSegmentsOnAScaledLine) {
  const MatchedTrajectories matched = ScaledLine(101);  // 100 m of ground truth
  EXPECT_DOUBLE_EQ(PathLength(matched.ground_truth), 100.0);
  const DriftTable table = ComputeDrift(matched, {{10.0, 20.0, 150.0}, 10});
  ASSERT_EQ(table.rows.size(), 2u);  // no 150 m segment on a 100 m path
  // A segment ends at the first pose more than the length away: 11 m for 10 m, so the
  // 10 % scale error is 1.1 m per 10 m.
  EXPECT_EQ(table.rows[0].num_segments, 9u);  // starts 0, 10, ..., 80
  EXPECT_NEAR(table.rows[0].translation_percent, 11.0, 1e-9);
  EXPECT_EQ(table.rows[1].num_segments, 8u);
  EXPECT_NEAR(table.rows[1].translation_percent, 10.5, 1e-9);
  EXPECT_NEAR(table.rows[1].rotation_deg_per_m, 0.0, 1e-12);
  EXPECT_EQ(table.num_segments, 17u);
  EXPECT_NEAR(table.translation_percent, (9 * 11.0 + 8 * 10.5) / 17.0, 1e-9);
}

TEST(DriftTest, RotationDriftInDegreesPerMetre) {
  MatchedTrajectories matched = ScaledLine(31);
  matched.estimate = matched.ground_truth;
  for (size_t k = 0; k < matched.estimate.size(); ++k) {
    matched.estimate[k] = PoseAt(matched.estimate[k].t_ns, static_cast<double>(k), 0.1 * k);
  }
  const DriftTable table = ComputeDrift(matched, {{10.0}, 1});
  ASSERT_EQ(table.rows.size(), 1u);
  EXPECT_EQ(table.rows[0].num_segments, 20u);  // starts 0..19 end at 11..30
  EXPECT_NEAR(table.rows[0].rotation_deg_per_m, 1.1 / 10.0, 1e-12);
}

TEST(DriftTest, DefaultLengths) {
  EXPECT_EQ(DefaultDriftLengths(30.0), (std::vector<double>{1, 2, 5, 10, 20}));
  EXPECT_EQ(DefaultDriftLengths(0.5), std::vector<double>());
  EXPECT_EQ(DefaultDriftLengths(3700.0),
            (std::vector<double>{100, 200, 300, 400, 500, 600, 700, 800}));
}

}  // namespace
}  // namespace perch::core
