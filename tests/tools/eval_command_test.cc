// Runs `perch eval` in-process on small synthetic trajectories, through the same CLI11
// parsing as the executable.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.h"
#include "core/trajectory_io.h"
#include "tests/support/test_data.h"
#include "tools/command.h"

namespace perch::tools {
namespace {

using core::SE3d;
using core::Trajectory;

constexpr int64_t kStartNs = 1'403'715'273'000'000'000;

// 10 s at 20 Hz: a climbing figure eight, heading along the motion.
Trajectory MakeFlight() {
  Trajectory poses;
  for (int64_t k = 0; k <= 200; ++k) {
    const double s = 0.05 * static_cast<double>(k);
    const Eigen::Vector3d p(4.0 * std::sin(0.6 * s), 2.0 * std::sin(1.2 * s), 1.0 + 0.1 * s);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3 * s, Eigen::Vector3d::UnitZ()));
    poses.push_back({kStartNs + k * 50'000'000, SE3d(q, p)});
  }
  return poses;
}

Trajectory Transformed(const Trajectory& poses, const SE3d& T, double scale = 1.0) {
  Trajectory out;
  for (const core::StampedPose& pose : poses) {
    const SE3d& P = pose.T_world_body;
    out.push_back(
        {pose.t_ns, SE3d(T.quaternion() * P.quaternion(), T * (scale * P.translation()))});
  }
  return out;
}

// Runs the command as main.cc does, exit code included; `error` gets what it prints on
// stderr.
int RunEval(std::vector<std::string> args, std::string* error = nullptr) {
  CLI::App app;
  CommandRunner run;
  AddEvalCommand(app, &run);
  args.insert(args.begin(), "eval");
  std::reverse(args.begin(), args.end());  // CLI11 takes the vector last argument first
  try {
    app.parse(args);
  } catch (const CLI::ParseError&) {
    return kExitUsage;
  }
  std::ostringstream err;
  const int code = RunCommand(run, err);
  if (error != nullptr) *error = err.str();
  return code;
}

nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream file(path);
  return nlohmann::json::parse(file);
}

class EvalCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::MakeTempDir();
    gt_ = (dir_ / "gt.tum").string();
    core::WriteTumTrajectory(gt_, MakeFlight());
  }

  std::string WriteEstimate(const std::string& name, const Trajectory& poses) {
    const std::string path = (dir_ / name).string();
    core::WriteTumTrajectory(path, poses);
    return path;
  }

  std::filesystem::path dir_;
  std::string gt_;
  const SE3d T_est_gt_{Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ())),
                       Eigen::Vector3d(10.0, -5.0, 2.0)};
};

TEST_F(EvalCommandTest, Se3AlignmentRemovesARigidFrameChange) {
  const std::string est = WriteEstimate("est.tum", Transformed(MakeFlight(), T_est_gt_));
  const std::string json = (dir_ / "report.json").string();
  ASSERT_EQ(RunEval({"--gt", gt_, "--est", est, "--json", json}), kExitOk);
  const nlohmann::json report = ReadJson(json);
  ASSERT_EQ(report["estimates"].size(), 1u);
  const nlohmann::json& e = report["estimates"][0];
  EXPECT_EQ(e["label"], "est");
  EXPECT_EQ(e["matched_poses"], 201);
  EXPECT_EQ(e["alignment"]["mode"], "se3");
  EXPECT_EQ(e["alignment"]["pairs"], 201);
  const Eigen::Vector3d t_gt_est = T_est_gt_.inverse().translation();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(e["alignment"]["t_gt_est_m"][i], t_gt_est(i), 1e-9);
  EXPECT_LT(e["ate"]["translation_m"]["rmse"].get<double>(), 1e-9);
  EXPECT_LT(e["ate"]["rotation_deg"]["max"].get<double>(), 1e-6);
  EXPECT_LT(e["rpe"]["translation_m"]["max"].get<double>(), 1e-9);
  EXPECT_GT(e["rpe"]["pairs"].get<int>(), 10);
  EXPECT_EQ(report["options"]["rpe"]["unit"], "m");
}

TEST_F(EvalCommandTest, ConstantOffsetWithoutAlignmentGivesThatOffsetAsAte) {
  // Up by 10 cm and 5 ms late, inside the default 10 ms association window.
  Trajectory shifted = MakeFlight();
  for (core::StampedPose& pose : shifted) {
    pose.t_ns += 5'000'000;
    pose.T_world_body.translation().z() += 0.1;
  }
  const std::string est = WriteEstimate("up.tum", shifted);
  const std::string json = (dir_ / "report.json").string();
  ASSERT_EQ(RunEval({"--gt", gt_, "--est", est, "--align", "none", "--json", json, "--rpe-delta",
                     "4", "--rpe-unit", "frames", "--drift-lengths", "2,5"}),
            kExitOk);
  const nlohmann::json e = ReadJson(json)["estimates"][0];
  EXPECT_EQ(e["matched_poses"], 201);
  const nlohmann::json& ate = e["ate"]["translation_m"];
  EXPECT_NEAR(ate["rmse"].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(ate["min"].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(ate["std"].get<double>(), 0.0, 1e-12);
  EXPECT_EQ(e["rpe"]["pairs"], 50);  // (0, 4), (4, 8), ..., (196, 200)
  EXPECT_LT(e["rpe"]["translation_m"]["max"].get<double>(), 1e-12);
  ASSERT_EQ(e["drift"]["lengths"].size(), 2u);
  EXPECT_EQ(e["drift"]["lengths"][1]["length_m"], 5.0);
  EXPECT_LT(e["drift"]["translation_percent"].get<double>(), 1e-9);

  // A 1 ms window leaves nothing to match: degenerate, no report written.
  std::filesystem::remove(json);
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", est, "--max-dt", "0.001", "--json", json}),
            kExitDegenerate);
  EXPECT_FALSE(std::filesystem::exists(json));
  // ... unless the offset is corrected.
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", est, "--max-dt", "0.001", "--offset", "-0.005"}),
            kExitOk);
}

TEST_F(EvalCommandTest, Sim3RecoversTheScaleOfAMonocularEstimate) {
  const std::string est = WriteEstimate("mono.tum", Transformed(MakeFlight(), T_est_gt_, 0.25));
  const std::string json = (dir_ / "report.json").string();
  ASSERT_EQ(RunEval({"--gt", gt_, "--est", est, "--align", "sim3", "--json", json}), kExitOk);
  const nlohmann::json e = ReadJson(json)["estimates"][0];
  EXPECT_NEAR(e["alignment"]["scale"].get<double>(), 4.0, 1e-9);
  EXPECT_LT(e["ate"]["translation_m"]["rmse"].get<double>(), 1e-9);
}

TEST_F(EvalCommandTest, SeveralEstimatesGetLabelsAndOnePlot) {
  const std::string a = WriteEstimate("a.tum", Transformed(MakeFlight(), T_est_gt_));
  Trajectory drifting = MakeFlight();
  for (size_t k = 0; k < drifting.size(); ++k) {
    drifting[k].T_world_body.translation().x() += 0.002 * static_cast<double>(k);
  }
  const std::string b = WriteEstimate("b.tum", drifting);
  const std::string json = (dir_ / "report.json").string();
  const std::string png = (dir_ / "plot.png").string();
  ASSERT_EQ(RunEval({"--gt", gt_, "--est", a, "--est", b, "--label", "rigid", "--label", "drifting",
                     "--align", "posyaw", "--json", json, "--plot", png}),
            kExitOk);
  const nlohmann::json report = ReadJson(json);
  ASSERT_EQ(report["estimates"].size(), 2u);
  EXPECT_EQ(report["estimates"][0]["label"], "rigid");
  EXPECT_EQ(report["estimates"][1]["label"], "drifting");
  EXPECT_GT(report["estimates"][1]["ate"]["translation_m"]["rmse"].get<double>(), 0.01);
  const cv::Mat image = cv::imread(png);
  EXPECT_EQ(image.cols, 1800);
  EXPECT_EQ(image.rows, 860);
}

TEST_F(EvalCommandTest, DegenerateInputsExitWithFour) {
  Trajectory two = MakeFlight();
  two.resize(2);
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", WriteEstimate("two.tum", two)}), kExitDegenerate);
  Trajectory later = MakeFlight();
  for (core::StampedPose& pose : later) pose.t_ns += 3'600'000'000'000;
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", WriteEstimate("later.tum", later)}), kExitDegenerate);
  // An RPE delta longer than the flight has no pairs.
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", gt_, "--rpe-delta", "1000"}), kExitDegenerate);
}

TEST_F(EvalCommandTest, BadInputsAndUsageErrors) {
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", (dir_ / "missing.tum").string()}), kExitBadInput);
  std::ofstream(dir_ / "bad.tum") << "1403715273.0 0 0 0 0 0 0 1\n1403715273.1 0 0 0 0 0 1\n";
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", (dir_ / "bad.tum").string(), "--strict"}),
            kExitBadInput);
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", gt_, "--label", "a", "--label", "b"}), kExitUsage);
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", gt_, "--align", "affine"}), kExitUsage);
  EXPECT_EQ(RunEval({"--gt", gt_}), kExitUsage);
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", gt_, "--json", (dir_ / "no" / "dir.json").string()}),
            kExitOutputError);
}

// One coordinate of 1e300 would make the RMSE inf and the std nan: the row is rejected and
// reported, and the rest is evaluated.
TEST_F(EvalCommandTest, HugeCoordinateIsARejectedRow) {
  const std::string est = (dir_ / "huge.tum").string();
  {
    std::ofstream out(est);
    out << std::ifstream(gt_).rdbuf();
    out << "1403715290.0 1e300 0 0 0 0 0 1\n";
  }
  const std::string json = (dir_ / "report.json").string();
  ASSERT_EQ(RunEval({"--gt", gt_, "--est", est, "--json", json}), kExitOk);
  const nlohmann::json e = ReadJson(json)["estimates"][0];
  EXPECT_EQ(e["rows_rejected"], 1);
  EXPECT_EQ(e["reject_messages"][0],
            est +
                ":203: value out of range in column 2 (expected a magnitude of at most 1e9, got "
                "'1e300')");
  EXPECT_LT(e["ate"]["translation_m"]["rmse"].get<double>(), 1e-9);
}

TEST_F(EvalCommandTest, FolderAsEstimateIsNamed) {
  std::string error;
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", dir_.string()}, &error), kExitBadInput);
  EXPECT_EQ(error, "error: " + dir_.string() + ": is a folder, not a file\n");
}

TEST_F(EvalCommandTest, KittiFilesArePairedByPoseNumber) {
  std::ofstream gt(dir_ / "gt.txt");
  std::ofstream est(dir_ / "est.txt");
  for (int k = 0; k < 50; ++k) {
    const double x = 0.5 * k;
    const double y = 0.02 * k * k;
    gt << "1 0 0 " << x << " 0 1 0 0 0 0 1 " << y << "\n";
    est << "1 0 0 " << x + 0.01 << " 0 1 0 0 0 0 1 " << y << "\n";
  }
  gt.close();
  est.close();
  const std::string json = (dir_ / "kitti.json").string();
  const std::string gt_path = (dir_ / "gt.txt").string();
  const std::string est_path = (dir_ / "est.txt").string();
  ASSERT_EQ(RunEval({"--gt", gt_path, "--est", est_path, "--align", "none", "--json", json,
                     "--plot", (dir_ / "kitti.png").string()}),
            kExitOk);
  const nlohmann::json e = ReadJson(json)["estimates"][0];
  EXPECT_EQ(e["association"], "pose number");
  EXPECT_EQ(e["matched_poses"], 50);
  EXPECT_NEAR(e["ate"]["translation_m"]["mean"].get<double>(), 0.01, 1e-12);
  EXPECT_EQ(RunEval({"--gt", gt_path, "--est", est_path, "--rpe-unit", "seconds"}), kExitBadInput);
  EXPECT_EQ(RunEval({"--gt", gt_, "--est", est_path}), kExitBadInput);  // TUM with KITTI
}

}  // namespace
}  // namespace perch::tools
