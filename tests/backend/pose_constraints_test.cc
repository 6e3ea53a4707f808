// The pose-constraint registrations: the relative-pose codec round-trips and refuses what
// it does not know; the builder follows the explicit loop-closure flag.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "backend/pose_constraints.h"
#include "core/error.h"

namespace perch::backend {
namespace {

core::SE3d Pose(double x, double yaw) {
  return core::SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())),
                    Eigen::Vector3d(x, 0.5 * x, 1.0));
}

core::RelativePoseMeasurement Measurement(int64_t from, int64_t to) {
  core::RelativePoseMeasurement m;
  m.t_from_ns = from;
  m.t_to_ns = to;
  m.T_from_to = Pose(0.3, 0.1);
  m.information = core::Matrix6d::Identity() * 1e4;
  return m;
}

std::string Encode(const KeyframeInput& input) {
  core::ByteWriter writer;
  for (const PoseConstraintKind& kind : PoseConstraintKinds()) kind.encode(input, &writer);
  return writer.Take();
}

KeyframeInput Decode(const std::string& bytes) {
  core::ByteReader reader(bytes, "test.bin");
  KeyframeInput input;
  for (const PoseConstraintKind& kind : PoseConstraintKinds()) kind.decode(&reader, &input);
  EXPECT_TRUE(reader.done());
  return input;
}

TEST(PoseConstraintsTest, RelativePosesRoundTrip) {
  KeyframeInput input;
  input.relative_poses = {Measurement(1, 2), Measurement(0, 2)};
  input.relative_poses[1].loop_closure = true;
  input.relative_poses[1].T_world_from = Pose(-2.0, 0.4);
  const KeyframeInput decoded = Decode(Encode(input));
  ASSERT_EQ(decoded.relative_poses.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const core::RelativePoseMeasurement& a = input.relative_poses[i];
    const core::RelativePoseMeasurement& b = decoded.relative_poses[i];
    EXPECT_EQ(a.t_from_ns, b.t_from_ns);
    EXPECT_EQ(a.t_to_ns, b.t_to_ns);
    EXPECT_EQ(a.T_from_to.matrix(), b.T_from_to.matrix());
    EXPECT_EQ(a.information, b.information);
    EXPECT_EQ(a.producer, b.producer);
    EXPECT_EQ(a.loop_closure, b.loop_closure);
    EXPECT_EQ(a.T_world_from.has_value(), b.T_world_from.has_value());
  }
  EXPECT_EQ(decoded.relative_poses[1].T_world_from->matrix(), Pose(-2.0, 0.4).matrix());
}

TEST(PoseConstraintsTest, UnknownProducerIsRefusedWithItsOffset) {
  KeyframeInput input;
  input.relative_poses = {Measurement(1, 2)};
  std::string bytes = Encode(input);
  const size_t producer_at = 4 + 2 * 8 + 7 * 8 + 36 * 8;
  ASSERT_EQ(bytes[producer_at], 0);
  bytes[producer_at] = 9;
  try {
    Decode(bytes);
    FAIL() << "producer 9 was read";
  } catch (const core::InputError& e) {
    EXPECT_EQ(std::string(e.what()), "test.bin: producer 9 at byte " + std::to_string(producer_at));
  }
}

class Poses : public PoseBlocks {
 public:
  double* Find(int64_t t_ns) override {
    if (t_ns == 1) return a_.data();
    if (t_ns == 2) return b_.data();
    return nullptr;
  }

 private:
  std::array<double, 7> a_{0, 0, 0, 0, 0, 0, 1};
  std::array<double, 7> b_{0.3, 0, 0, 0, 0, 0, 1};
};

// The relative-pose builder over two keyframes (t = 1 and 2) in a graph.
struct RelativePoseGraph {
  explicit RelativePoseGraph(const BackendConfig& config = BackendConfig()) {
    graph.AddPoseBlock(poses.Find(1));
    graph.AddPoseBlock(poses.Find(2));
    builder = PoseConstraintKinds().front().make(config.factors, &graph, &counters);
  }
  void Add(const KeyframeInput& input) { builder->AddFactors(input, poses, &graph); }

  FactorGraph graph;
  Poses poses;
  HealthCounters counters;
  std::unique_ptr<PoseConstraintBuilder> builder;
};

TEST(PoseConstraintsTest, OnlyFlaggedLoopClosuresMayReachOutOfTheGraph) {
  RelativePoseGraph g;
  const HealthCounters& counters = g.counters;
  EXPECT_EQ(counters.pose_constraints.at("rejected_relative_poses"), 0);
  KeyframeInput input;
  input.relative_poses = {Measurement(1, 2), Measurement(0, 2), Measurement(0, 2),
                          Measurement(0, 2)};
  input.relative_poses[1].T_world_from = Pose(0.0, 0.0);  // not flagged: rejected
  input.relative_poses[2].loop_closure = true;            // no T_world_from: rejected
  input.relative_poses[3].loop_closure = true;
  input.relative_poses[3].T_world_from = Pose(0.0, 0.0);  // held fixed
  g.Add(input);
  EXPECT_EQ(g.graph.NumFactors(FactorSource::kIcp), 2);
  EXPECT_EQ(counters.pose_constraints.at("rejected_relative_poses"), 2);
  EXPECT_EQ(counters.pose_constraints.at("fixed_from_relative_poses"), 1);
}

TEST(PoseConstraintsTest, DisabledSourceAddsNothing) {
  BackendConfig config;
  config.factors.icp.enabled = false;
  RelativePoseGraph g(config);
  KeyframeInput input;
  input.relative_poses = {Measurement(1, 2)};
  g.Add(input);
  EXPECT_EQ(g.graph.NumFactors(FactorSource::kIcp), 0);
  EXPECT_EQ(g.counters.pose_constraints.at("rejected_relative_poses"), 0);
}

}  // namespace
}  // namespace perch::backend
