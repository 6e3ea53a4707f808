#include "tools/g2o_pose_graph.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/error.h"

namespace perch::tools {
namespace {

core::SE3d Pose(double yaw, double x) {
  return core::SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())),
                    Eigen::Vector3d(x, 0.5 * x, 1.0 / 3.0));
}

TEST(G2oPoseGraphTest, OdometryEdgesAndMeasurementsBetweenKnownKeyframes) {
  const std::map<int64_t, core::SE3d> poses = {
      {100, Pose(0.0, 0.0)}, {200, Pose(0.1, 1.0)}, {300, Pose(0.25, 2.0)}};
  core::RelativePoseMeasurement loop;
  loop.t_from_ns = 100;
  loop.t_to_ns = 300;
  loop.T_from_to = Pose(0.2, 1.9);
  loop.information = Eigen::Matrix<double, 6, 6>::Identity() * 7.0;
  core::RelativePoseMeasurement outside = loop;
  outside.t_from_ns = 50;  // no such keyframe
  const Eigen::Matrix<double, 6, 6> odometry = Eigen::Matrix<double, 6, 6>::Identity() * 3.0;
  std::vector<int64_t> stamps;
  int skipped = -1;
  const G2oPoseGraph graph = BuildPoseGraph(poses, {loop, outside}, odometry, &stamps, &skipped);
  EXPECT_EQ(stamps, (std::vector<int64_t>{100, 200, 300}));
  EXPECT_EQ(skipped, 1);
  ASSERT_EQ(graph.vertices.size(), 3u);
  ASSERT_EQ(graph.edges.size(), 3u);
  EXPECT_EQ(graph.fixed, std::vector<int>{0});
  const G2oEdge& second = graph.edges[1];
  EXPECT_EQ(second.from, 1);
  EXPECT_EQ(second.to, 2);
  const core::SE3d composed = graph.vertices[1].T_world_body * second.T_from_to;
  EXPECT_LT((composed.translation() - poses.at(300).translation()).norm(), 1e-12);
  EXPECT_EQ(second.information, odometry);
  const G2oEdge& measured = graph.edges[2];
  EXPECT_EQ(measured.from, 0);
  EXPECT_EQ(measured.to, 2);
  EXPECT_EQ(measured.information, loop.information);
}

TEST(G2oPoseGraphTest, TextParsesBackToTheSameNumbers) {
  G2oPoseGraph graph;
  graph.vertices = {{0, Pose(0.0, 0.0)}, {1, Pose(0.7, -3.1)}};
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity() * 1e4;
  information(0, 5) = information(5, 0) = 1.0 / 7.0;
  graph.edges = {{0, 1, Pose(0.7, -3.1), information}};
  graph.fixed = {0};
  const std::string text = G2oText(graph);
  EXPECT_NE(text.find("VERTEX_SE3:QUAT 1 "), std::string::npos) << text;
  EXPECT_NE(text.find("EDGE_SE3:QUAT 0 1 "), std::string::npos) << text;
  const G2oPoseGraph read = ParseG2o(text, "graph.g2o");
  ASSERT_EQ(read.vertices.size(), 2u);
  ASSERT_EQ(read.edges.size(), 1u);
  EXPECT_EQ(read.fixed, graph.fixed);
  EXPECT_EQ(read.vertices[1].T_world_body.translation(),
            graph.vertices[1].T_world_body.translation());
  EXPECT_LT((read.vertices[1].T_world_body.quaternion().coeffs() -
             graph.vertices[1].T_world_body.quaternion().coeffs())
                .norm(),
            1e-15);
  EXPECT_EQ(read.edges[0].information, information);
}

TEST(G2oPoseGraphTest, MalformedLinesNameTheFileAndLine) {
  const std::string vertex = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n";
  std::string information;
  for (int i = 0; i < 21; ++i) information += " 1";
  const std::vector<std::string> bad = {
      vertex + "VERTEX_SE2 1 0 0 0\n",                                  // unsupported tag
      vertex + "EDGE_SE3:QUAT 0 5 0 0 0 0 0 0 1" + information + "\n",  // unknown vertex
      vertex + "EDGE_SE3:QUAT 0 0 0 0 0 0 0 0 1 1 1\n",                 // short information
      vertex + "VERTEX_SE3:QUAT 1 0 0 x 0 0 0 1\n",                     // not a number
      vertex + "VERTEX_SE3:QUAT 1 0 0 0 0 0 0 2\n",                     // not a rotation
      vertex + vertex,                                                  // defined twice
      vertex + "FIX 3\n",                                               // unknown vertex
      "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1 9\n"};                           // extra number
  // The well-formed edge parses (so the cases above fail for their own reason).
  EXPECT_EQ(
      ParseG2o(vertex + "EDGE_SE3:QUAT 0 0 0 0 0 0 0 0 1" + information + "\n", "g").edges.size(),
      1u);
  for (const std::string& text : bad) {
    try {
      ParseG2o(text, "graph.g2o");
      FAIL() << "read: " << text;
    } catch (const core::InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("graph.g2o:", 0), 0u) << e.what();
    }
  }
}

}  // namespace
}  // namespace perch::tools
