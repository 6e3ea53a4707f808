#include "core/euroc_streams.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::core {
namespace {

TEST(ImuCsvReaderTest, StreamsValidRowsAndRejectsBadOnes) {
  const auto dir = test::MakeTempDir();
  std::ofstream(dir / "imu.csv") << "#timestamp [ns],wx,wy,wz,ax,ay,az\n"
                                    "100,0.1,0.2,0.3,1,2,3\n"
                                    "100,0.1,0.2,0.3,1,2,3\n"  // duplicate
                                    "200,0.1,0.2,0.3,1,2\n"    // 6 columns
                                    "2e2,0.1,0.2,0.3,1,2,3\n"  // not an integer
                                    "300,0.1,nan,0.3,1,2,3\n"  // non-finite
                                    "400,-0.1,0.2,0.3,1,2,9.81\n";
  ImuCsvReader reader(dir / "imu.csv");
  ImuSample sample;
  ASSERT_TRUE(reader.Next(&sample));
  EXPECT_EQ(sample.t_ns, 100);
  EXPECT_EQ(sample.gyro, Eigen::Vector3d(0.1, 0.2, 0.3));
  ASSERT_TRUE(reader.Next(&sample));
  EXPECT_EQ(sample.t_ns, 400);
  EXPECT_EQ(sample.accel.z(), 9.81);
  EXPECT_FALSE(reader.Next(&sample));
  const RowRejects& rejects = reader.rejects();
  EXPECT_EQ(rejects.accepted(), 2u);
  EXPECT_EQ(rejects.rejected(), 4u);
  EXPECT_EQ(rejects.count(RejectKind::kDuplicateTime), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kColumnCount), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kBadNumber), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kNonFinite), 1u);
  const std::string file = (dir / "imu.csv").string();
  EXPECT_EQ(rejects.messages()[2],
            file + ":5: bad timestamp in column 1 (expected an integer in ns, got '2e2')");
}

TEST(GroundTruthCsvReaderTest, ReadsAllThreeLayouts) {
  const auto dir = test::MakeTempDir();
  std::ofstream(dir / "state.csv") << "1,1,2,3,0,1,0,0,0.1,0.2,0.3,0.01,0.02,0.03,0.4,0.5,0.6\n";
  std::ofstream(dir / "vicon.csv") << "1,1,2,3,1,0,0,0\n2,1,2,3,0,0,0,0\n";
  std::ofstream(dir / "leica.csv") << "5,1,2,3\n";
  GroundTruthState state;

  GroundTruthCsvReader full(dir / "state.csv");
  ASSERT_TRUE(full.Next(&state));
  EXPECT_EQ(full.layout(), GroundTruthLayout::kStateEstimate);
  EXPECT_TRUE(state.has_velocity_and_biases);
  EXPECT_NEAR(state.T_world_body.quaternion().x(), 1.0, 1e-12);  // w-first in the file
  EXPECT_EQ(state.accel_bias, Eigen::Vector3d(0.4, 0.5, 0.6));

  GroundTruthCsvReader vicon(dir / "vicon.csv");
  ASSERT_TRUE(vicon.Next(&state));
  EXPECT_EQ(vicon.layout(), GroundTruthLayout::kPose);
  EXPECT_FALSE(state.has_velocity_and_biases);
  EXPECT_FALSE(vicon.Next(&state));  // zero quaternion rejected
  EXPECT_EQ(vicon.rejects().rejected(), 1u);

  GroundTruthCsvReader leica(dir / "leica.csv");
  ASSERT_TRUE(leica.Next(&state));
  EXPECT_EQ(leica.layout(), GroundTruthLayout::kPosition);
  EXPECT_FALSE(state.has_rotation);
  EXPECT_EQ(state.T_world_body.translation(), Eigen::Vector3d(1, 2, 3));
}

TEST(GroundTruthCsvReaderTest, UnknownLayoutThrows) {
  const auto dir = test::MakeTempDir();
  std::ofstream(dir / "bad.csv") << "1,2,3,4,5\n";
  GroundTruthCsvReader reader(dir / "bad.csv");
  GroundTruthState state;
  EXPECT_THROW(reader.Next(&state), InputError);
}

TEST(FindGroundTruthCsvTest, PrefersStateEstimate) {
  const auto dir = test::MakeTempDir();
  EXPECT_TRUE(FindGroundTruthCsv(dir).empty());
  std::filesystem::create_directories(dir / "vicon0");
  std::ofstream(dir / "vicon0" / "data.csv") << "";
  EXPECT_EQ(FindGroundTruthCsv(dir), dir / "vicon0" / "data.csv");
  std::filesystem::create_directories(dir / "state_groundtruth_estimate0");
  std::ofstream(dir / "state_groundtruth_estimate0" / "data.csv") << "";
  EXPECT_EQ(FindGroundTruthCsv(dir), dir / "state_groundtruth_estimate0" / "data.csv");
}

}  // namespace
}  // namespace perch::core
