#include "core/trajectory_io.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::core {
namespace {

std::filesystem::path WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

std::string ErrorMessage(const std::filesystem::path& path, const TrajectoryReadOptions& options) {
  try {
    ReadTrajectory(path, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(TrajectoryIoTest, TumWriteReadRoundTripIsExact) {
  const auto dir = test::MakeTempDir();
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const Trajectory written = {
      {-1'500'000'001, SE3d(q, Eigen::Vector3d(0.1, -2.5e-7, 1e9 / 3.0))},
      {7, SE3d()},
      {1'403'715'273'262'142'976, SE3d(q.conjugate(), Eigen::Vector3d(1.0 / 3.0, 2, -3))},
  };
  WriteTumTrajectory(dir / "traj.tum", written);
  const LoadedTrajectory read = ReadTrajectory(dir / "traj.tum");
  EXPECT_EQ(read.format, TrajectoryFormat::kTum);
  EXPECT_TRUE(read.has_timestamps);
  ASSERT_EQ(read.poses.size(), written.size());
  for (size_t k = 0; k < written.size(); ++k) {
    EXPECT_EQ(read.poses[k].t_ns, written[k].t_ns);
    EXPECT_EQ(read.poses[k].T_world_body.translation(), written[k].T_world_body.translation());
    // Re-normalizing an already unit quaternion may move its last bit.
    EXPECT_LT(read.poses[k].T_world_body.quaternion().angularDistance(
                  written[k].T_world_body.quaternion()),
              1e-15);
  }
  std::ifstream file(dir / "traj.tum");
  std::string header, line;
  std::getline(file, header);
  std::getline(file, line);
  EXPECT_EQ(line.substr(0, line.find(' ')), "-1.500000001");
}

TEST(TrajectoryIoTest, DetectsFormatFromExtensionAndColumns) {
  const auto dir = test::MakeTempDir();
  const auto tum = WriteText(dir / "a.txt", "# t x y z qx qy qz qw\n1 0 0 0 0 0 0 1\n");
  const auto kitti = WriteText(dir / "b.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n");
  const auto euroc = WriteText(dir / "c.csv", "1,0,0,0,1,0,0,0\n");
  const auto commas = WriteText(dir / "d.txt", "1,0,0,0,1,0,0,0\n");
  const auto other = WriteText(dir / "e.txt", "\n# header\n1 2 3 4 5\n");
  EXPECT_EQ(DetectTrajectoryFormat(tum), TrajectoryFormat::kTum);
  EXPECT_EQ(DetectTrajectoryFormat(kitti), TrajectoryFormat::kKitti);
  EXPECT_EQ(DetectTrajectoryFormat(euroc), TrajectoryFormat::kEuroc);
  EXPECT_EQ(DetectTrajectoryFormat(commas), TrajectoryFormat::kEuroc);
  try {
    DetectTrajectoryFormat(other);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              other.string() +
                  ":3: cannot detect the trajectory format (expected 8 columns for TUM, 12 for "
                  "KITTI or commas for EuRoC, got 5 columns)");
  }
  EXPECT_THROW(DetectTrajectoryFormat(dir / "missing.txt"), InputError);
}

// One row stamped 1000 s late: it is accepted (nothing later is known yet) and every later
// good row is rejected, each message naming the line that jumped.
TEST(TrajectoryIoTest, ClockJumpNamesTheLineThatJumped) {
  const auto dir = test::MakeTempDir();
  const auto path = WriteText(dir / "jump.txt",
                              "1.0 0 0 0 0 0 0 1\n"
                              "2.0 0 0 0 0 0 0 1\n"
                              "1002.0 0 0 0 0 0 0 1\n"
                              "3.0 0 0 0 0 0 0 1\n"
                              "4.0 0 0 0 0 0 0 1\n");
  try {
    ReadTrajectory(path, {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string f = path.string();
    EXPECT_EQ(std::string(e.what()),
              f +
                  ": 3 accepted, 2 rejected (2 non-increasing timestamp); more than 5 % of rows "
                  "rejected\n  " +
                  f +
                  ":4: non-increasing timestamp (expected > 1002000000000 of line 3, got "
                  "3000000000)\n  " +
                  f +
                  ":5: non-increasing timestamp (expected > 1002000000000 of line 3, got "
                  "4000000000)");
  }
}

TEST(TrajectoryIoTest, RejectsEachKindOfBadTumRowWithExactMessages) {
  const auto dir = test::MakeTempDir();
  const auto path = WriteText(dir / "bad.txt",
                              "# t x y z qx qy qz qw\n"
                              "1.0 0 0 0 0 0 0 1\n"
                              "2.0 0 0 0 0 0 1\n"
                              "3.0 0 x 0 0 0 0 1\n"
                              "4.0 0 0 inf 0 0 0 1\n"
                              "0.5 0 0 0 0 0 0 1\n"
                              "1.0 0 0 0 0 0 0 1\n"
                              "abc 0 0 0 0 0 0 1\n"
                              "5.0 0 0 0 0 0 0 0\n"
                              "6.000000001 1 2 3 0 0 0 1\n");
  TrajectoryReadOptions lenient;
  lenient.max_rejected_fraction = 1.0;
  const LoadedTrajectory read = ReadTrajectory(path, lenient);
  ASSERT_EQ(read.poses.size(), 2u);
  EXPECT_EQ(read.poses[1].t_ns, 6'000'000'001);
  EXPECT_EQ(read.poses[1].T_world_body.translation(), Eigen::Vector3d(1, 2, 3));
  const RowRejects& rejects = read.rejects;
  EXPECT_EQ(rejects.accepted(), 2u);
  EXPECT_EQ(rejects.rejected(), 7u);
  EXPECT_EQ(rejects.count(RejectKind::kColumnCount), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kBadNumber), 3u);
  EXPECT_EQ(rejects.count(RejectKind::kNonFinite), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kNonIncreasingTime), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kDuplicateTime), 1u);
  const std::string f = path.string();
  const std::vector<std::string> expected = {
      f + ":3: wrong column count (expected 8 columns, got 7)",
      f + ":4: bad number in column 3 (expected a number, got 'x')",
      f + ":5: non-finite value in column 4 (expected a finite number, got 'inf')",
      f + ":6: non-increasing timestamp (expected > 1000000000 of line 2, got 500000000)",
      f + ":7: duplicate timestamp (expected > 1000000000 of line 2, got 1000000000)",
      f + ":8: bad timestamp in column 1 (expected a time in seconds, got 'abc')",
      f + ":9: zero quaternion (expected a unit quaternion, got norm 0.000000)",
  };
  EXPECT_EQ(rejects.messages(), expected);
}

TEST(TrajectoryIoTest, StrictModeAndRejectedFractionDecideWhetherAFileIsUsable) {
  const auto dir = test::MakeTempDir();
  std::string text;
  for (int k = 1; k <= 99; ++k) text += std::to_string(k) + " 0 0 0 0 0 0 1\n";
  text += "100 0 0 0 0 0 1\n";  // one bad row in 100
  const auto path = WriteText(dir / "one_bad.txt", text);

  TrajectoryReadOptions options;
  options.max_rejected_fraction = 0.01;
  EXPECT_EQ(ReadTrajectory(path, options).poses.size(), 99u);
  options.strict = true;
  EXPECT_EQ(ErrorMessage(path, options),
            path.string() +
                ": 99 accepted, 1 rejected (1 column count); strict mode allows no "
                "rejected rows\n  " +
                path.string() + ":100: wrong column count (expected 8 columns, got 7)");
  options.strict = false;
  options.max_rejected_fraction = 0.005;
  EXPECT_NE(ErrorMessage(path, options).find("% of rows rejected"), std::string::npos);

  const auto empty = WriteText(dir / "empty.txt", "# only a header\n");
  options.format = TrajectoryFormat::kTum;
  EXPECT_EQ(ErrorMessage(empty, options), empty.string() + ": no poses (read as tum; " +
                                              empty.string() + ": 0 accepted, 0 rejected)");
}

TEST(TrajectoryIoTest, KittiRowsAreNumberedAndProjectedOntoSo3) {
  const auto dir = test::MakeTempDir();
  // A rotation about z by 0.1 rad, printed with 5 digits and scaled by 1.001.
  const auto path = WriteText(dir / "poses.txt",
                              "1 0 0 0 0 1 0 0 0 0 1 0\n"
                              "1 0 0 0 0 1 0\n"
                              "0.99600 -0.09993 0 1.5 0.09993 0.99600 0 -2 0 0 1.001 3\n");
  TrajectoryReadOptions options;
  options.max_rejected_fraction = 0.5;
  const LoadedTrajectory read = ReadTrajectory(path, options);
  EXPECT_EQ(read.format, TrajectoryFormat::kKitti);
  EXPECT_FALSE(read.has_timestamps);
  ASSERT_EQ(read.poses.size(), 2u);
  EXPECT_EQ(read.poses[0].t_ns, 0);
  EXPECT_EQ(read.poses[1].t_ns, 2);  // the rejected row keeps its number
  const Eigen::Matrix3d R = read.poses[1].T_world_body.rotationMatrix();
  EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
  EXPECT_NEAR(Eigen::AngleAxisd(R).angle(), 0.1, 1e-4);
  EXPECT_EQ(read.poses[1].T_world_body.translation(), Eigen::Vector3d(1.5, -2, 3));
}

TEST(TrajectoryIoTest, ReadsEurocGroundTruthAndKnowsPositionOnlyFiles) {
  const auto dir = test::MakeTempDir();
  const auto vicon = WriteText(dir / "vicon.csv",
                               "#timestamp [ns],x,y,z,qw,qx,qy,qz\n"
                               "1403715273262142976,1,2,3,0,1,0,0\n"
                               "1403715273312142976,1,2,4,1,0,0,0\n");
  const LoadedTrajectory poses = ReadTrajectory(vicon);
  EXPECT_EQ(poses.format, TrajectoryFormat::kEuroc);
  EXPECT_TRUE(poses.has_rotation);
  ASSERT_EQ(poses.poses.size(), 2u);
  EXPECT_EQ(poses.poses[0].t_ns, 1403715273262142976);
  EXPECT_NEAR(poses.poses[0].T_world_body.quaternion().x(), 1.0, 1e-15);  // w first in EuRoC

  const auto leica = WriteText(dir / "leica.csv", "5,1,2,3\n6,1,2,3.5\n");
  const LoadedTrajectory positions = ReadTrajectory(leica);
  EXPECT_FALSE(positions.has_rotation);
  EXPECT_EQ(positions.poses[1].T_world_body.translation(), Eigen::Vector3d(1, 2, 3.5));
}

}  // namespace
}  // namespace perch::core
