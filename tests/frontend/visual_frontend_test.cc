#include "frontend/visual/visual_frontend.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/error.h"
#include "core/lie.h"
#include "tests/frontend/synthetic_scene.h"

namespace perch::frontend {
namespace {

constexpr int64_t kFramePeriodNs = 50'000'000;  // 20 Hz

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return core::AngleBetween(a, b) * 180.0 / M_PI;
}

// A flight over the textured plane, body = camera (TestCamera has T_body_cam = identity).
class VisualFrontendTest : public ::testing::Test {
 protected:
  VisualFrontendTest() : camera_(test::TestCamera()), plane_(test::SharedTexture(), 0.005) {}

  static core::SE3d FlightPose(int i) {
    const double t = 0.05 * i;
    const core::SE3d T = test::LookDown(0.25 * std::sin(0.8 * t), 0.15 * std::sin(1.1 * t),
                                        2.0 + 0.1 * std::sin(0.6 * t));
    return T * core::SE3d(core::ExpSO3(Eigen::Vector3d(0.03 * std::sin(t), 0.02 * std::cos(t),
                                                       0.15 * std::sin(0.5 * t))),
                          Eigen::Vector3d::Zero());
  }

  FrameResult Process(VisualFrontend* frontend, int i, const core::SE3d& T_world_cam,
                      const core::SE3d* T_world_cam_previous) {
    images_.left = plane_.Render(camera_, T_world_cam);
    images_.right = plane_.Render(camera_, T_world_cam, camera_.baseline_m());
    images_.rectified = true;
    FrameInput input;
    input.t_ns = 1'000'000'000 + i * kFramePeriodNs;
    input.stereo = &images_;
    if (T_world_cam_previous != nullptr) {
      input.gyro_rotation_prior =
          T_world_cam_previous->quaternion().conjugate() * T_world_cam.quaternion();
    }
    return frontend->ProcessFrame(input);
  }

  StereoCamera camera_;
  test::TexturedPlane plane_;
  StereoImages images_;
};

TEST_F(VisualFrontendTest, TracksASyntheticFlight) {
  VisualFrontend frontend(VisualFrontendConfig{}, camera_);
  frontend.SetInitialPose(FlightPose(0));
  std::set<uint64_t> announced;
  int keyframes = 0;
  for (int i = 0; i < 60; ++i) {
    const core::SE3d truth = FlightPose(i);
    const core::SE3d previous = FlightPose(i - 1);
    const FrameResult result = Process(&frontend, i, truth, i > 0 ? &previous : nullptr);
    ASSERT_EQ(result.status, i == 0 ? TrackingStatus::kInitialized : TrackingStatus::kTracking)
        << "frame " << i;
    EXPECT_LT((result.T_world_body.translation() - truth.translation()).norm(), 0.02) << i;
    EXPECT_LT(AngleDeg(result.T_world_body.quaternion(), truth.quaternion()), 0.3) << i;
    if (i > 0) {
      EXPECT_GT(result.counters.inlier_features, 80) << i;
    }
    if (!result.is_keyframe) {
      EXPECT_FALSE(result.observations.has_value());
      continue;
    }
    ++keyframes;
    ASSERT_TRUE(result.observations.has_value());
    EXPECT_EQ(result.observations->t_ns, result.t_ns);
    for (const core::NewLandmark& landmark : result.new_landmarks) {
      EXPECT_TRUE(announced.insert(landmark.id).second);
      EXPECT_NEAR(landmark.p_world_initial.z(), 0.0, 0.05);  // on the plane
      EXPECT_GT(landmark.covariance(2, 2), 0.0);
    }
    int right = 0;
    for (const core::FeatureObservation& observation : result.observations->observations) {
      EXPECT_EQ(announced.count(observation.landmark_id), 1u);
      right += observation.camera_index == 1 ? 1 : 0;
    }
    EXPECT_GT(right, 50);
  }
  EXPECT_GE(keyframes, 3);
}

// With fewer reprojection tries than occupied grid cells, the tried cells still cover the
// whole image (not only its top rows).
TEST_F(VisualFrontendTest, ReprojectionCapKeepsTheWholeImage) {
  VisualFrontendConfig config;
  config.tracking.max_reprojected_features = 60;
  VisualFrontend frontend(config, camera_);
  frontend.SetInitialPose(FlightPose(0));
  int checked = 0;
  for (int i = 0; i < 40; ++i) {
    const core::SE3d truth = FlightPose(i);
    const core::SE3d previous = FlightPose(i - 1);
    const FrameResult result = Process(&frontend, i, truth, i > 0 ? &previous : nullptr);
    ASSERT_NE(result.status, TrackingStatus::kLost) << i;
    if (i == 0 || !result.observations.has_value()) continue;
    std::set<uint64_t> fresh;
    for (const core::NewLandmark& landmark : result.new_landmarks) fresh.insert(landmark.id);
    double v_min = camera_.height();
    double v_max = 0.0;
    for (const core::FeatureObservation& o : result.observations->observations) {
      if (o.camera_index != 0 || fresh.count(o.landmark_id) > 0) continue;
      v_min = std::min(v_min, o.uv_px.y());
      v_max = std::max(v_max, o.uv_px.y());
    }
    EXPECT_LT(v_min, camera_.height() / 4.0) << "frame " << i;
    EXPECT_GT(v_max, 3.0 * camera_.height() / 4.0) << "frame " << i;
    ++checked;
  }
  EXPECT_GE(checked, 2);
}

TEST_F(VisualFrontendTest, StaysPutOnAStillCamera) {
  VisualFrontend frontend(VisualFrontendConfig{}, camera_);
  const core::SE3d pose = test::LookDown(0.1, -0.1, 1.5);
  frontend.SetInitialPose(pose);
  for (int i = 0; i < 10; ++i) {
    const FrameResult result = Process(&frontend, i, pose, i > 0 ? &pose : nullptr);
    EXPECT_LT((result.T_world_body.translation() - pose.translation()).norm(), 1e-3);
    EXPECT_LT(AngleDeg(result.T_world_body.quaternion(), pose.quaternion()), 0.02);
  }
}

TEST_F(VisualFrontendTest, RelocalizesAfterAJump) {
  VisualFrontend frontend(VisualFrontendConfig{}, camera_);
  frontend.SetInitialPose(FlightPose(0));
  for (int i = 0; i < 5; ++i) Process(&frontend, i, FlightPose(i), nullptr);
  // A dropped stretch of video: the camera is suddenly 25 cm and 10 deg away.
  const core::SE3d jumped = FlightPose(4) * core::SE3d(core::ExpSO3(Eigen::Vector3d(0, 0, 0.17)),
                                                       Eigen::Vector3d(0.2, -0.15, 0.05));
  const FrameResult result = Process(&frontend, 5, jumped, nullptr);
  EXPECT_EQ(result.status, TrackingStatus::kRelocalized);
  EXPECT_LT((result.T_world_body.translation() - jumped.translation()).norm(), 0.02);
  EXPECT_LT(AngleDeg(result.T_world_body.quaternion(), jumped.quaternion()), 0.3);
  EXPECT_EQ(Process(&frontend, 6, jumped, &jumped).status, TrackingStatus::kTracking);
}

TEST_F(VisualFrontendTest, ReportsLossAndReinitializes) {
  VisualFrontend frontend(VisualFrontendConfig{}, camera_);
  const core::SE3d pose = test::LookDown(0.0, 0.0, 2.0);
  frontend.SetInitialPose(pose);
  for (int i = 0; i < 3; ++i) Process(&frontend, i, pose, nullptr);
  // A black frame (lens covered): nothing to track, nothing to build a map from.
  images_.left = cv::Mat::zeros(camera_.height(), camera_.width(), CV_8U);
  images_.right = images_.left.clone();
  FrameInput input;
  input.t_ns = 1'000'000'000 + 3 * kFramePeriodNs;
  input.stereo = &images_;
  const FrameResult lost = frontend.ProcessFrame(input);
  EXPECT_EQ(lost.status, TrackingStatus::kLost);
  EXPECT_FALSE(lost.is_keyframe);
  EXPECT_TRUE(lost.new_landmarks.empty());
  EXPECT_LT((lost.T_world_body.translation() - pose.translation()).norm(), 1e-3);
  // The view comes back: a new map at the predicted pose, reported as such.
  const FrameResult back = Process(&frontend, 4, pose, nullptr);
  EXPECT_EQ(back.status, TrackingStatus::kReinitialized);
  EXPECT_TRUE(back.is_keyframe);
  EXPECT_FALSE(back.new_landmarks.empty());
  EXPECT_EQ(Process(&frontend, 5, pose, nullptr).status, TrackingStatus::kTracking);
}

TEST_F(VisualFrontendTest, FollowsBackendCorrections) {
  VisualFrontend frontend(VisualFrontendConfig{}, camera_);
  const core::SE3d pose = test::LookDown(0.0, 0.0, 2.0);
  frontend.SetInitialPose(pose);
  const FrameResult first = Process(&frontend, 0, pose, nullptr);
  ASSERT_TRUE(first.is_keyframe);
  // The backend moves the keyframe and its landmarks by 10 cm along x.
  const core::SE3d shift(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1, 0, 0));
  BackendUpdate update;
  update.T_world_body_by_t_ns[first.t_ns] = shift * first.T_world_body;
  for (const core::NewLandmark& landmark : first.new_landmarks) {
    update.p_world_by_landmark_id[landmark.id] = shift * landmark.p_world_initial;
  }
  update.p_world_by_landmark_id[999999] = Eigen::Vector3d::Zero();  // unknown: ignored
  frontend.UpdateFromBackend(update);
  const FrameResult next = Process(&frontend, 1, pose, &pose);
  EXPECT_EQ(next.status, TrackingStatus::kTracking);
  EXPECT_LT((next.T_world_body.translation() - (shift * pose).translation()).norm(), 1e-3);
}

TEST_F(VisualFrontendTest, RejectsBadInput) {
  VisualFrontend frontend(VisualFrontendConfig{}, camera_);
  FrameInput input;
  input.t_ns = 5;
  EXPECT_THROW(frontend.ProcessFrame(input), core::InputError);
  images_.left = cv::Mat::zeros(100, 100, CV_8U);
  images_.right = images_.left;
  images_.rectified = true;
  input.stereo = &images_;
  EXPECT_THROW(frontend.ProcessFrame(input), core::InputError);
  images_.left = cv::Mat::zeros(camera_.height(), camera_.width(), CV_8U);
  images_.right = images_.left;
  images_.rectified = false;  // raw, but no calibration to rectify with
  EXPECT_THROW(frontend.ProcessFrame(input), core::InputError);
  Process(&frontend, 0, test::LookDown(0, 0, 2), nullptr);
  input.t_ns = 1'000'000'000;  // the same time again
  images_.rectified = true;
  EXPECT_THROW(frontend.ProcessFrame(input), core::InputError);
}

TEST(VisualFrontendConfigTest, InvalidConfigIsRejected) {
  VisualFrontendConfig config;
  config.sparse_alignment.coarsest_level = 7;
  EXPECT_THROW(VisualFrontend(config, test::TestCamera()), core::ConfigValueError);
}

}  // namespace
}  // namespace perch::frontend
