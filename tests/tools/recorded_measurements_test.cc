#include "tools/recorded_measurements.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

core::SE3d Pose(double angle, double x) {
  return core::SE3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d(1, 2, 3).normalized())),
      Eigen::Vector3d(x, -2.0 * x, 0.1 + x));
}

// Two keyframes that use every field, the second without the optional ones.
std::vector<RecordedKeyframe> Keyframes() {
  RecordedKeyframe a;
  a.input.t_ns = 1'000'000'000;
  a.input.observations.t_ns = a.input.t_ns;
  a.input.observations.observations = {{7, 0, {100.25, 200.5}, 0.15}, {7, 1, {90.125, 200.5}, 0.3}};
  a.input.new_landmarks = {{7, {1.0, 2.0, 3.0}, Eigen::Matrix3d::Identity() * 0.01}};
  a.input.new_landmarks[0].covariance(0, 1) = 1e-3;  // not symmetric: stored as is
  a.input.T_world_body_guess = Pose(0.3, 1.0);
  a.input.imu_time_offset_ns = -1234;
  core::ImuSegment imu;
  imu.t0_ns = 900'000'000;
  imu.t1_ns = 1'000'000'000;
  for (int64_t t = imu.t0_ns; t <= imu.t1_ns; t += 50'000'000) {
    core::ImuSample sample;
    sample.t_ns = t;
    sample.gyro = Eigen::Vector3d(0.1, -0.2, 1e-17 * t);
    sample.accel = Eigen::Vector3d(0.0, 0.1, 9.81);
    imu.samples.push_back(sample);
  }
  a.input.imu = imu;
  core::RelativePoseMeasurement icp;
  icp.t_from_ns = 500'000'000;
  icp.t_to_ns = a.input.t_ns;
  icp.T_from_to = Pose(-0.1, 0.5);
  icp.information = Eigen::Matrix<double, 6, 6>::Identity() * 1e4;
  icp.information(2, 4) = icp.information(4, 2) = 3.0;
  icp.loop_closure = true;
  icp.T_world_from = Pose(0.2, -1.0);
  a.input.relative_poses = {icp};
  a.estimate.emplace();
  a.estimate->t_ns = a.input.t_ns;
  a.estimate->SetPose(Pose(0.31, 1.01));
  a.estimate->SetVelocity({1.0, 2.0, -0.5});
  a.estimate->SetGyroBias({1e-3, 2e-3, -3e-3});
  a.estimate->SetAccelBias({0.01, 0.02, 0.03});

  RecordedKeyframe b;
  b.input.t_ns = 1'100'000'000;
  b.input.observations.t_ns = b.input.t_ns;
  return {a, b};
}

void ExpectPoseEq(const core::SE3d& a, const core::SE3d& b) {
  EXPECT_EQ(a.translation(), b.translation());
  EXPECT_EQ(a.quaternion().coeffs(), b.quaternion().coeffs());
}

void ExpectSame(const RecordedKeyframe& a, const RecordedKeyframe& b) {
  EXPECT_EQ(a.input.t_ns, b.input.t_ns);
  EXPECT_EQ(b.input.observations.t_ns, b.input.t_ns);
  ASSERT_EQ(a.input.observations.observations.size(), b.input.observations.observations.size());
  for (size_t i = 0; i < a.input.observations.observations.size(); ++i) {
    const auto& x = a.input.observations.observations[i];
    const auto& y = b.input.observations.observations[i];
    EXPECT_EQ(x.landmark_id, y.landmark_id);
    EXPECT_EQ(x.camera_index, y.camera_index);
    EXPECT_EQ(x.uv_px, y.uv_px);
    EXPECT_EQ(x.sigma_px, y.sigma_px);
  }
  ASSERT_EQ(a.input.new_landmarks.size(), b.input.new_landmarks.size());
  for (size_t i = 0; i < a.input.new_landmarks.size(); ++i) {
    EXPECT_EQ(a.input.new_landmarks[i].id, b.input.new_landmarks[i].id);
    EXPECT_EQ(a.input.new_landmarks[i].p_world_initial, b.input.new_landmarks[i].p_world_initial);
    EXPECT_EQ(a.input.new_landmarks[i].covariance, b.input.new_landmarks[i].covariance);
  }
  ASSERT_EQ(a.input.T_world_body_guess.has_value(), b.input.T_world_body_guess.has_value());
  if (a.input.T_world_body_guess)
    ExpectPoseEq(*a.input.T_world_body_guess, *b.input.T_world_body_guess);
  EXPECT_EQ(a.input.imu_time_offset_ns, b.input.imu_time_offset_ns);
  ASSERT_EQ(a.input.imu.has_value(), b.input.imu.has_value());
  if (a.input.imu) {
    EXPECT_EQ(a.input.imu->t0_ns, b.input.imu->t0_ns);
    EXPECT_EQ(a.input.imu->t1_ns, b.input.imu->t1_ns);
    ASSERT_EQ(a.input.imu->samples.size(), b.input.imu->samples.size());
    for (size_t i = 0; i < a.input.imu->samples.size(); ++i) {
      EXPECT_EQ(a.input.imu->samples[i].t_ns, b.input.imu->samples[i].t_ns);
      EXPECT_EQ(a.input.imu->samples[i].gyro, b.input.imu->samples[i].gyro);
      EXPECT_EQ(a.input.imu->samples[i].accel, b.input.imu->samples[i].accel);
    }
  }
  ASSERT_EQ(a.input.relative_poses.size(), b.input.relative_poses.size());
  for (size_t i = 0; i < a.input.relative_poses.size(); ++i) {
    const auto& x = a.input.relative_poses[i];
    const auto& y = b.input.relative_poses[i];
    EXPECT_EQ(x.t_from_ns, y.t_from_ns);
    EXPECT_EQ(x.t_to_ns, y.t_to_ns);
    ExpectPoseEq(x.T_from_to, y.T_from_to);
    EXPECT_EQ(x.information, y.information);
    EXPECT_EQ(x.producer, y.producer);
    EXPECT_EQ(x.loop_closure, y.loop_closure);
    ASSERT_EQ(x.T_world_from.has_value(), y.T_world_from.has_value());
    if (x.T_world_from) ExpectPoseEq(*x.T_world_from, *y.T_world_from);
  }
  ASSERT_EQ(a.estimate.has_value(), b.estimate.has_value());
  if (a.estimate) {
    EXPECT_EQ(a.estimate->t_ns, b.estimate->t_ns);
    EXPECT_EQ(a.estimate->pose, b.estimate->pose);
    EXPECT_EQ(a.estimate->velocity, b.estimate->velocity);
    EXPECT_EQ(a.estimate->gyro_bias, b.estimate->gyro_bias);
    EXPECT_EQ(a.estimate->accel_bias, b.estimate->accel_bias);
  }
}

TEST(RecordedMeasurementsTest, KeyframesRoundTripBitExactly) {
  const std::vector<RecordedKeyframe> keyframes = Keyframes();
  const std::vector<RecordedKeyframe> decoded = DecodeKeyframes(EncodeKeyframes(keyframes), "k");
  ASSERT_EQ(decoded.size(), keyframes.size());
  for (size_t i = 0; i < keyframes.size(); ++i) ExpectSame(keyframes[i], decoded[i]);
}

TEST(RecordedMeasurementsTest, EveryTruncationIsAnInputError) {
  const std::string bytes = EncodeKeyframes(Keyframes());
  for (size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_THROW(DecodeKeyframes(std::string_view(bytes).substr(0, n), "k"), core::InputError)
        << n << " of " << bytes.size() << " bytes";
  }
  EXPECT_THROW(DecodeKeyframes(bytes + "x", "k"), core::InputError);  // trailing bytes
}

TEST(RecordedMeasurementsTest, CorruptFieldsAreInputErrorsWithTheirOffset) {
  const std::string good = EncodeKeyframes(Keyframes());
  std::string magic = good;
  magic[0] = 'X';
  EXPECT_THROW(DecodeKeyframes(magic, "k"), core::InputError);
  std::string version = good;
  version[8] = 1;
  try {
    DecodeKeyframes(version, "keyframes.bin");
    FAIL() << "version 1 was read";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("keyframes.bin: format version 1"), std::string::npos)
        << e.what();
  }
  // The first keyframe's estimate flag (after magic, version, count and t_ns).
  std::string flag = good;
  flag[8 + 4 + 4 + 8] = 7;
  EXPECT_THROW(DecodeKeyframes(flag, "k"), core::InputError);
  // Its estimate's first quaternion component made huge: not a rotation.
  std::string quaternion = good;
  const double huge = 1e3;
  std::memcpy(&quaternion[8 + 4 + 4 + 8 + 1 + 3 * 8], &huge, sizeof huge);
  EXPECT_THROW(DecodeKeyframes(quaternion, "k"), core::InputError);
  // Keyframes out of order.
  std::vector<RecordedKeyframe> keyframes = Keyframes();
  keyframes[1].input.t_ns = keyframes[0].input.t_ns;
  EXPECT_THROW(DecodeKeyframes(EncodeKeyframes(keyframes), "k"), core::InputError);
}

// The pose-constraint kinds are tagged sections: a file whose keyframe has none reads as
// holding no relative poses, an unknown kind is refused with its offset.
TEST(RecordedMeasurementsTest, PoseConstraintSectionsAreTagged) {
  RecordedKeyframe keyframe;
  keyframe.input.t_ns = 5;
  std::string bytes = EncodeKeyframes({keyframe});
  // Header 16 bytes; t_ns, three flags, time offset, two counts: 8 + 1 + 1 + 8 + 1 + 4 + 4.
  const size_t sections_at = 16 + 27;
  ASSERT_EQ(bytes.size(), sections_at + 1 + 1 + 4 + 4);  // one section: relative poses, 0
  std::string unknown = bytes;
  unknown[sections_at + 1] = 7;
  try {
    DecodeKeyframes(unknown, "keyframes.bin");
    FAIL() << "kind 7 was read";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pose-constraint kind 7 (expected 0 to 0) at byte " +
                                         std::to_string(sections_at + 1)),
              std::string::npos)
        << e.what();
  }
  std::string none = bytes.substr(0, sections_at + 1);
  none[sections_at] = 0;
  EXPECT_TRUE(DecodeKeyframes(none, "k").at(0).input.relative_poses.empty());
}

TEST(RecordedMeasurementsTest, FolderRoundTripKeepsTheRigExactly) {
  const fs::path dir = test::MakeTempDir() / "measurements";
  RecordedMeasurements recorded;
  recorded.rig.left = {"cam0",
                       752,
                       480,
                       20.0,
                       458.654,
                       457.296,
                       367.215,
                       248.375,
                       core::DistortionModel::kRadialTangential,
                       {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05},
                       Pose(0.01, 0.1)};
  recorded.rig.right = recorded.rig.left;
  recorded.rig.right.name = "cam1";
  recorded.rig.right.distortion_model = core::DistortionModel::kNone;
  recorded.rig.right.distortion.clear();
  recorded.rig.imu = {200.0, 1.6968e-04, 1.9393e-05, 2.0000e-3, 3.0000e-3, Pose(-0.02, 0.3)};
  recorded.keyframes = Keyframes();
  recorded.provenance = {{"dataset", "/somewhere"}};
  WriteRecordedMeasurements(dir, recorded);
  const RecordedMeasurements read = ReadRecordedMeasurements(dir);
  EXPECT_EQ(RigJson(read.rig), RigJson(recorded.rig));
  EXPECT_EQ(read.rig.left.fx, recorded.rig.left.fx);
  EXPECT_EQ(read.rig.left.distortion, recorded.rig.left.distortion);
  EXPECT_EQ(read.rig.imu.gyro_noise_density, recorded.rig.imu.gyro_noise_density);
  ExpectPoseEq(read.rig.imu.T_body_imu, recorded.rig.imu.T_body_imu);
  EXPECT_EQ(read.provenance["dataset"], "/somewhere");
  ASSERT_EQ(read.keyframes.size(), 2u);
  ExpectSame(recorded.keyframes[0], read.keyframes[0]);

  // A manifest that does not match its keyframe file is refused.
  std::ofstream(dir / "keyframes.bin", std::ios::binary) << EncodeKeyframes({Keyframes()[0]});
  EXPECT_THROW(ReadRecordedMeasurements(dir), core::InputError);
}

TEST(RecordedMeasurementsTest, MissingFolderSaysHowToRecord) {
  try {
    ReadRecordedMeasurements(test::MakeTempDir() / "measurements");
    FAIL() << "nothing was there to read";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.record_measurements"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace perch::tools
