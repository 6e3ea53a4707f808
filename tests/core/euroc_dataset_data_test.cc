// Reads the real EuRoC V1_01_easy micro cut in ../shared/data.

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "core/error.h"
#include "core/euroc_dataset.h"
#include "core/stereo_image_loader.h"
#include "tests/support/test_data.h"

namespace perch::core {
namespace {

// The micro cut keeps 95 images per camera, but cam1/data.csv still lists 4 more whose
// files were not copied: they are rejected as missing files (4 of 99 rows, under the
// default 5 % limit).
EurocReadOptions MicroOptions() { return EurocReadOptions(); }

TEST(EurocDatasetDataTest, ReadsCalibration) {
  PERCH_REQUIRE_SHARED_DATA(dir, "euroc/V1_01_easy_micro");
  const EurocDataset dataset(dir, MicroOptions());
  EXPECT_EQ(dataset.mav0_dir(), dir / "mav0");
  const CameraCalibration& cam0 = dataset.calibration().left;
  EXPECT_EQ(cam0.name, "cam0");
  EXPECT_EQ(cam0.width, 752);
  EXPECT_EQ(cam0.height, 480);
  EXPECT_EQ(cam0.rate_hz, 20.0);
  EXPECT_EQ(cam0.fx, 458.654);
  EXPECT_EQ(cam0.fy, 457.296);
  EXPECT_EQ(cam0.cx, 367.215);
  EXPECT_EQ(cam0.cy, 248.375);
  EXPECT_EQ(cam0.distortion_model, DistortionModel::kRadialTangential);
  EXPECT_EQ(cam0.distortion,
            (std::vector<double>{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}));
  const Eigen::Matrix4d T_body_cam0 = cam0.T_body_cam.matrix();
  const Eigen::RowVector4d first_row(0.0148655429818, -0.999880929698, 0.00414029679422,
                                     -0.0216401454975);
  // The rotation block is projected onto SO(3); EuRoC's is orthonormal to ~1e-10.
  EXPECT_LT((T_body_cam0.row(0) - first_row).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(T_body_cam0(0, 3), -0.0216401454975);

  EXPECT_EQ(dataset.calibration().right.fx, 457.587);
  const double baseline_m =
      (cam0.T_body_cam.inverse() * dataset.calibration().right.T_body_cam).translation().norm();
  EXPECT_NEAR(baseline_m, 0.110, 0.001);

  const ImuCalibration& imu = dataset.calibration().imu;
  EXPECT_EQ(imu.rate_hz, 200.0);
  EXPECT_EQ(imu.gyro_noise_density, 1.6968e-04);
  EXPECT_EQ(imu.gyro_random_walk, 1.9393e-05);
  EXPECT_EQ(imu.accel_noise_density, 2.0e-3);
  EXPECT_EQ(imu.accel_random_walk, 3.0e-3);
  EXPECT_TRUE(imu.T_body_imu.matrix().isIdentity(0.0));
}

TEST(EurocDatasetDataTest, PairsAllStereoFrames) {
  PERCH_REQUIRE_SHARED_DATA(dir, "euroc/V1_01_easy_micro");
  const EurocDataset dataset(dir, MicroOptions());
  StereoFrameReader reader = dataset.ReadStereo();
  StereoFrame frame, first;
  size_t pairs = 0;
  while (reader.Next(&frame)) {
    if (pairs == 0) first = frame;
    EXPECT_EQ(frame.t_ns, frame.t_right_ns);  // hardware-triggered: identical stamps
    ++pairs;
  }
  EXPECT_EQ(pairs, 95u);
  EXPECT_EQ(reader.unpaired_left(), 0u);
  EXPECT_EQ(reader.unpaired_right(), 0u);
  EXPECT_EQ(reader.left_rejects().rejected(), 0u);
  EXPECT_EQ(reader.right_rejects().accepted(), 95u);
  EXPECT_EQ(reader.right_rejects().count(RejectKind::kMissingFile), 4u);
  EXPECT_EQ(first.t_ns, 1403715273262142976);
  EXPECT_EQ(first.left_path, dir / "mav0" / "cam0" / "data" / "1403715273262142976.png");

  cv::Mat left, right;
  LoadStereoImages(first, dataset.calibration(), &left, &right);
  EXPECT_EQ(left.cols, 752);
  EXPECT_EQ(left.rows, 480);
  EXPECT_EQ(right.type(), CV_8UC1);
}

TEST(EurocDatasetDataTest, StreamsImuAndGroundTruthInOrder) {
  PERCH_REQUIRE_SHARED_DATA(dir, "euroc/V1_01_easy_micro");
  const EurocDataset dataset(dir, MicroOptions());
  ImuCsvReader imu = dataset.ReadImu();
  ImuSample sample;
  size_t count = 0;
  int64_t last_t_ns = 0;
  while (imu.Next(&sample)) {
    if (count == 0) {
      EXPECT_EQ(sample.t_ns, 1403715273262142976);
      EXPECT_EQ(sample.gyro.x(), -0.0020943951023931952);
      EXPECT_EQ(sample.accel.z(), -3.6938381666666662);
    } else {
      EXPECT_GT(sample.t_ns, last_t_ns);
    }
    last_t_ns = sample.t_ns;
    ++count;
  }
  EXPECT_EQ(count, 29120u);  // `grep -c '^[0-9]' imu0/data.csv`
  EXPECT_EQ(imu.rejects().rejected(), 0u);

  ASSERT_TRUE(dataset.has_ground_truth());
  GroundTruthCsvReader ground_truth = dataset.ReadGroundTruth();
  GroundTruthState state;
  count = 0;
  while (ground_truth.Next(&state)) {
    if (count > 0) {
      EXPECT_GT(state.t_ns, last_t_ns);
    }
    last_t_ns = state.t_ns;
    ++count;
  }
  EXPECT_EQ(count, 2895u);
  EXPECT_EQ(ground_truth.layout(), GroundTruthLayout::kStateEstimate);
  EXPECT_EQ(ground_truth.rejects().rejected(), 0u);
}

TEST(EurocDatasetDataTest, SummaryAndLimits) {
  PERCH_REQUIRE_SHARED_DATA(dir, "euroc/V1_01_easy_micro");
  const EurocDataset dataset(dir / "mav0", MicroOptions());
  const EurocSummary summary = dataset.Summarize();
  EXPECT_EQ(summary.cam0.count(), 95u);
  EXPECT_EQ(summary.cam1.count(), 95u);
  EXPECT_EQ(summary.stereo.count(), 95u);
  EXPECT_EQ(summary.stereo.LongGaps(), 0u);
  EXPECT_EQ(summary.imu.count(), 29120u);
  EXPECT_EQ(summary.ground_truth.count(), 2895u);
  EXPECT_NO_THROW(summary.Enforce(MicroOptions()));
  EurocReadOptions tight;
  tight.max_rejected_fraction = 0.01;
  EXPECT_THROW(summary.Enforce(tight), InputError);
}

}  // namespace
}  // namespace perch::core
