// The visual frontend on the real EuRoC excerpt: 95 stereo frames of V1_01_easy while the
// MAV sits on the ground with its rotors spinning (ground truth moves less than 1 cm).

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "core/euroc_dataset.h"
#include "core/lie.h"
#include "core/stereo_image_loader.h"
#include "core/time.h"
#include "frontend/visual/visual_frontend.h"
#include "tests/support/test_data.h"

namespace perch::frontend {
namespace {

// Body rotation between two times from the gyro (rectangle rule, no bias correction: the
// bias of about 0.02 rad/s adds under 0.1 deg over the excerpt).
class GyroIntegrator {
 public:
  GyroIntegrator(core::ImuCsvReader reader, const core::SE3d& T_body_imu)
      : reader_(std::move(reader)), q_body_imu_(T_body_imu.quaternion()) {
    has_sample_ = reader_.Next(&sample_);
  }

  // R_prev_cur of the body from t0_ns to t1_ns.
  Eigen::Quaterniond Between(int64_t t0_ns, int64_t t1_ns) {
    Eigen::Quaterniond q_imu = Eigen::Quaterniond::Identity();
    while (has_sample_ && sample_.t_ns < t1_ns) {
      core::ImuSample next;
      if (!reader_.Next(&next)) {
        has_sample_ = false;
        break;
      }
      const int64_t begin = std::max(sample_.t_ns, t0_ns);
      const int64_t end = std::min(next.t_ns, t1_ns);
      if (end > begin) {
        q_imu =
            q_imu * core::ExpSO3(Eigen::Vector3d(sample_.gyro * core::NsToSeconds(end - begin)));
      }
      if (next.t_ns > t1_ns) {
        sample_ = next;
        break;
      }
      sample_ = next;
    }
    return q_body_imu_ * q_imu * q_body_imu_.conjugate();
  }

 private:
  core::ImuCsvReader reader_;
  Eigen::Quaterniond q_body_imu_;
  core::ImuSample sample_;
  bool has_sample_ = false;
};

TEST(VisualFrontendEurocDataTest, StillMavStaysPutOverTheWholeExcerpt) {
  PERCH_REQUIRE_SHARED_DATA(dir, "euroc/V1_01_easy_micro");
  const core::EurocDataset dataset(dir);
  const core::StereoRigCalibration& rig = dataset.calibration();
  VisualFrontend frontend(VisualFrontendConfig{}, rig);
  GyroIntegrator gyro(dataset.ReadImu(), rig.imu.T_body_imu);
  core::StereoFrameReader reader = dataset.ReadStereo();
  core::StereoFrame frame;
  StereoImages images;
  int frames = 0, keyframes = 0;
  int64_t previous_t_ns = 0;
  core::SE3d first;
  double max_translation = 0.0, max_angle_deg = 0.0;
  while (reader.Next(&frame)) {
    core::LoadStereoImages(frame, rig, &images.left, &images.right);
    FrameInput input;
    input.t_ns = frame.t_ns;
    input.stereo = &images;
    if (frames > 0) input.gyro_rotation_prior = gyro.Between(previous_t_ns, frame.t_ns);
    const FrameResult result = frontend.ProcessFrame(input);
    ASSERT_EQ(result.status, frames == 0 ? TrackingStatus::kInitialized : TrackingStatus::kTracking)
        << "frame " << frames;
    EXPECT_GT(frames == 0 ? result.counters.new_landmarks : result.counters.inlier_features, 60)
        << "frame " << frames;
    if (frames == 0) first = result.T_world_body;
    max_translation =
        std::max(max_translation, (result.T_world_body.translation() - first.translation()).norm());
    max_angle_deg = std::max(
        max_angle_deg,
        core::AngleBetween(result.T_world_body.quaternion(), first.quaternion()) * 180.0 / M_PI);
    keyframes += result.is_keyframe ? 1 : 0;
    previous_t_ns = frame.t_ns;
    ++frames;
  }
  EXPECT_EQ(frames, 95);
  EXPECT_LT(max_translation, 0.02);
  EXPECT_LT(max_angle_deg, 0.5);
  EXPECT_GE(keyframes, 1);
  std::cout << "max drift " << max_translation * 100 << " cm, " << max_angle_deg << " deg over "
            << frames << " frames, " << keyframes << " keyframes\n";
}

}  // namespace
}  // namespace perch::frontend
