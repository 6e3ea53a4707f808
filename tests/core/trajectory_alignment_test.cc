#include "core/trajectory_alignment.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "core/error.h"

namespace perch::core {
namespace {

// A 3D flight with turns, climbs and changing orientation.
Trajectory MakeFlight(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  Trajectory trajectory;
  for (size_t k = 0; k < n; ++k) {
    const double s = 0.1 * static_cast<double>(k);
    const Eigen::Vector3d p(3.0 * std::cos(s) + noise(rng), 2.0 * std::sin(1.3 * s) + noise(rng),
                            1.0 + 0.5 * std::sin(0.7 * s) + noise(rng));
    const Eigen::Quaterniond q(Eigen::AngleAxisd(s, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.1 * std::sin(s), Eigen::Vector3d::UnitX()));
    trajectory.push_back({static_cast<int64_t>(k) * 50'000'000, SE3d(q, p)});
  }
  return trajectory;
}

// Ground truth = s * R * estimate + t (a Sim(3) of the estimate's world frame).
Trajectory Transform(const Trajectory& trajectory, double s, const Eigen::Matrix3d& R,
                     const Eigen::Vector3d& t) {
  AlignmentResult transform;
  transform.R_gt_est = R;
  transform.t_gt_est = t;
  transform.scale = s;
  return ApplyAlignment(transform, trajectory);
}

Eigen::Matrix3Xd PositionMatrix(const Trajectory& trajectory) {
  Eigen::Matrix3Xd positions(3, trajectory.size());
  for (size_t k = 0; k < trajectory.size(); ++k) {
    positions.col(k) = trajectory[k].T_world_body.translation();
  }
  return positions;
}

std::string DegenerateMessage(const MatchedTrajectories& matched, AlignmentMode mode) {
  try {
    EstimateAlignment(matched, {mode, 0});
  } catch (const DegenerateInputError& e) {
    return e.what();
  }
  return "no error";
}

const Eigen::Matrix3d kRotation =
    Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.5, 1.0).normalized()).toRotationMatrix();
const Eigen::Vector3d kTranslation(4.0, -3.0, 0.5);

TEST(AssociateByTimeTest, PairsNearestPosesOneToOneWithinMaxDt) {
  Trajectory gt;
  for (int64_t t : {0, 100, 200, 300, 400}) gt.push_back({t, SE3d()});
  Trajectory est;
  // 95 and 108 both have gt 100 nearest; 95 is closer and keeps it.
  for (int64_t t : {-50, 95, 108, 230, 305, 900}) est.push_back({t, SE3d()});
  const MatchedTrajectories matched = AssociateByTime(gt, est, 20);
  ASSERT_EQ(matched.estimate.size(), 2u);
  EXPECT_EQ(matched.estimate[0].t_ns, 95);
  EXPECT_EQ(matched.ground_truth[0].t_ns, 100);
  EXPECT_EQ(matched.estimate[1].t_ns, 305);
  EXPECT_EQ(matched.ground_truth[1].t_ns, 300);

  // With +90 ns the estimate times become 40, 185, 198, 320, 395, 990.
  const MatchedTrajectories shifted = AssociateByTime(gt, est, 20, 90);
  ASSERT_EQ(shifted.estimate.size(), 3u);
  EXPECT_EQ(shifted.estimate[0].t_ns, 108);  // 198 beats 185 for gt 200
  EXPECT_EQ(shifted.ground_truth[0].t_ns, 200);
  EXPECT_EQ(shifted.ground_truth[1].t_ns, 300);
  EXPECT_EQ(shifted.ground_truth[2].t_ns, 400);
}

TEST(AssociateByTimeTest, NoOverlapThrowsWithBothTimeRanges) {
  const Trajectory gt = {{0, SE3d()}, {1'000'000'000, SE3d()}};
  const Trajectory est = {{5'000'000'000, SE3d()}, {6'000'000'000, SE3d()}};
  try {
    AssociateByTime(gt, est, 10'000'000);
    FAIL() << "expected DegenerateInputError";
  } catch (const DegenerateInputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "no estimate pose is within 0.010000 s of a ground-truth pose (ground truth "
              "[0.000, 1.000] s, estimate with offset [5.000, 6.000] s)");
  }
}

TEST(AssociateByIndexTest, MatchesEqualRowNumbers) {
  const Trajectory gt = {{0, SE3d()}, {1, SE3d()}, {2, SE3d()}, {3, SE3d()}};
  const Trajectory est = {{1, SE3d()}, {3, SE3d()}, {4, SE3d()}};
  const MatchedTrajectories matched = AssociateByIndex(gt, est);
  ASSERT_EQ(matched.estimate.size(), 2u);
  EXPECT_EQ(matched.ground_truth[1].t_ns, 3);
  EXPECT_THROW(AssociateByIndex(gt, {{7, SE3d()}}), DegenerateInputError);
}

TEST(EstimateAlignmentTest, Sim3RecoversKnownScaleRotationAndTranslation) {
  MatchedTrajectories matched;
  matched.estimate = MakeFlight(200, 1);
  matched.ground_truth = Transform(matched.estimate, 2.5, kRotation, kTranslation);
  const AlignmentResult result = EstimateAlignment(matched, {AlignmentMode::kSim3, 0});
  EXPECT_EQ(result.num_pairs, 200u);
  EXPECT_NEAR(result.scale, 2.5, 1e-12);
  EXPECT_LT((result.R_gt_est - kRotation).norm(), 1e-12);
  EXPECT_LT((result.t_gt_est - kTranslation).norm(), 1e-12);
  const Trajectory aligned = ApplyAlignment(result, matched.estimate);
  EXPECT_LT(aligned[17].T_world_body.quaternion().angularDistance(
                matched.ground_truth[17].T_world_body.quaternion()),
            1e-12);
}

TEST(EstimateAlignmentTest, Se3AndSim3MatchEigenUmeyamaOnNoisyData) {
  MatchedTrajectories matched;
  matched.estimate = MakeFlight(300, 2);
  matched.ground_truth = Transform(MakeFlight(300, 3), 0.8, kRotation, kTranslation);
  const Eigen::Matrix3Xd est = PositionMatrix(matched.estimate);
  const Eigen::Matrix3Xd gt = PositionMatrix(matched.ground_truth);
  for (const bool with_scale : {false, true}) {
    const Eigen::Matrix4d reference = Eigen::umeyama(est, gt, with_scale);
    const AlignmentResult result =
        EstimateAlignment(matched, {with_scale ? AlignmentMode::kSim3 : AlignmentMode::kSE3, 0});
    const double scale = reference.topLeftCorner<3, 3>().col(0).norm();
    EXPECT_NEAR(result.scale, scale, 1e-9 * scale);
    EXPECT_LT((result.R_gt_est - reference.topLeftCorner<3, 3>() / scale).norm(), 1e-9);
    const Eigen::Vector3d t = reference.topRightCorner<3, 1>();
    EXPECT_LT((result.t_gt_est - t).norm(), 1e-9 * t.norm());
    if (!with_scale) {
      EXPECT_EQ(result.scale, 1.0);
    }
  }
}

TEST(EstimateAlignmentTest, PositionYawRecoversYawAndTranslationAndNeverFitsRollOrPitch) {
  MatchedTrajectories matched;
  matched.estimate = MakeFlight(200, 4);
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(-2.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  matched.ground_truth = Transform(matched.estimate, 1.0, yaw, kTranslation);
  AlignmentResult result = EstimateAlignment(matched, {AlignmentMode::kPositionYaw, 0});
  EXPECT_LT((result.R_gt_est - yaw).norm(), 1e-12);
  EXPECT_LT((result.t_gt_est - kTranslation).norm(), 1e-12);
  EXPECT_EQ(result.scale, 1.0);

  // A tilted estimate frame: SE(3) would fit the tilt, position+yaw must not.
  const Eigen::Matrix3d tilted =
      yaw * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  matched.ground_truth = Transform(matched.estimate, 1.0, tilted, kTranslation);
  result = EstimateAlignment(matched, {AlignmentMode::kPositionYaw, 0});
  EXPECT_EQ(result.R_gt_est.col(2), Eigen::Vector3d::UnitZ());
  EXPECT_EQ(result.R_gt_est.row(2), Eigen::RowVector3d::UnitZ());
  EXPECT_LT((EstimateAlignment(matched, {AlignmentMode::kSE3, 0}).R_gt_est - tilted).norm(), 1e-12);
}

TEST(EstimateAlignmentTest, OriginAlignsTheFirstPoseExactly) {
  MatchedTrajectories matched;
  matched.estimate = MakeFlight(20, 4);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  matched.ground_truth = Transform(matched.estimate, 1.0, R, kTranslation);
  // Only the first pose counts: moving the others does not change the alignment.
  for (size_t k = 1; k < matched.estimate.size(); ++k) {
    matched.estimate[k].T_world_body = SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(k, 0, 0));
  }
  const AlignmentResult result = EstimateAlignment(matched, {AlignmentMode::kOrigin, 0});
  EXPECT_LT((result.R_gt_est - R).norm(), 1e-12);
  EXPECT_LT((result.t_gt_est - kTranslation).norm(), 1e-12);
  const Trajectory aligned = ApplyAlignment(result, {matched.estimate.front()});
  EXPECT_LT((aligned.front().T_world_body.translation() -
             matched.ground_truth.front().T_world_body.translation())
                .norm(),
            1e-12);
  EXPECT_EQ(result.num_pairs, 1u);
}

TEST(EstimateAlignmentTest, AlignFirstNUsesOnlyTheFirstPairs) {
  MatchedTrajectories matched;
  matched.estimate = MakeFlight(100, 5);
  matched.ground_truth = Transform(matched.estimate, 1.0, kRotation, kTranslation);
  // After pose 20 the estimate drifts away by a growing offset.
  for (size_t k = 20; k < 100; ++k) {
    matched.estimate[k].T_world_body.translation() += Eigen::Vector3d(0.1, 0.0, 0.05) * (k - 19.0);
  }
  const AlignmentResult first = EstimateAlignment(matched, {AlignmentMode::kSE3, 20});
  EXPECT_EQ(first.num_pairs, 20u);
  EXPECT_LT((first.R_gt_est - kRotation).norm(), 1e-12);
  EXPECT_LT((first.t_gt_est - kTranslation).norm(), 1e-12);
  const AlignmentResult all = EstimateAlignment(matched, {AlignmentMode::kSE3, 0});
  EXPECT_EQ(all.num_pairs, 100u);
  EXPECT_GT((all.t_gt_est - kTranslation).norm(), 0.1);
  EXPECT_EQ(EstimateAlignment(matched, {AlignmentMode::kSE3, 1000}).num_pairs, 100u);
}

TEST(EstimateAlignmentTest, NoneIsTheIdentity) {
  const AlignmentResult result = EstimateAlignment({}, {AlignmentMode::kNone, 0});
  EXPECT_EQ(result.R_gt_est, Eigen::Matrix3d::Identity());
  EXPECT_EQ(result.t_gt_est, Eigen::Vector3d::Zero());
  EXPECT_EQ(result.num_pairs, 0u);
}

TEST(EstimateAlignmentTest, DegenerateInputsThrowClearMessages) {
  MatchedTrajectories two;
  two.estimate = MakeFlight(2, 6);
  two.ground_truth = two.estimate;
  EXPECT_EQ(DegenerateMessage(two, AlignmentMode::kSim3),
            "cannot align (sim3): needs at least 3 matched poses, got 2");

  MatchedTrajectories still;
  still.ground_truth = MakeFlight(10, 7);
  still.estimate =
      Trajectory(10, {0, SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 2, 3))});
  EXPECT_EQ(DegenerateMessage(still, AlignmentMode::kSE3),
            "cannot align: the estimate positions have no spatial spread (rms 0.000000 m over 10 "
            "poses)");

  MatchedTrajectories line;
  for (int k = 0; k < 10; ++k) {
    line.estimate.push_back(
        {k, SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(k, 2.0 * k, 0))});
  }
  line.ground_truth = Transform(line.estimate, 1.0, kRotation, kTranslation);
  EXPECT_EQ(DegenerateMessage(line, AlignmentMode::kSE3),
            "cannot align: the matched positions are collinear or uncorrelated, so the rotation is "
            "undefined (10 poses)");

  MatchedTrajectories vertical;
  for (int k = 0; k < 10; ++k) {
    vertical.estimate.push_back(
        {k, SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 1, k))});
  }
  vertical.ground_truth = MakeFlight(10, 8);
  EXPECT_EQ(DegenerateMessage(vertical, AlignmentMode::kPositionYaw),
            "cannot align: the estimate positions have no horizontal spread (rms 0.000000 m over "
            "10 poses)");
}

}  // namespace
}  // namespace perch::core
