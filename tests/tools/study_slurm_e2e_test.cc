// perch study through a real single-node Slurm cluster (scripts/slurm_single_node.sh:
// munged, slurmctld and slurmd started here, stopped by pid): the array job's results equal
// the local workers'. Skips with the reason when the cluster cannot run on this machine.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/test_data.h"
#include "tests/tools/run_support.h"
#include "tools/command.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

class SingleNodeCluster {
 public:
  explicit SingleNodeCluster(const fs::path& dir) : dir_(dir) {
    const fs::path reason = dir.parent_path() / "cluster.err";
    const int status = std::system(
        ("bash " + Script() + " start " + dir.string() + " > /dev/null 2> " + reason.string())
            .c_str());
    started_ = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    skipped_ = WIFEXITED(status) && WEXITSTATUS(status) == 77;
    message_ = test::ReadText(reason);
  }
  ~SingleNodeCluster() {
    if (started_ || !skipped_) std::system(("bash " + Script() + " stop " + dir_.string()).c_str());
  }
  bool started() const { return started_; }
  bool skipped() const { return skipped_; }
  const std::string& message() const { return message_; }

 private:
  static std::string Script() {
    return (test::SourceDir() / "scripts" / "slurm_single_node.sh").string();
  }
  fs::path dir_;
  bool started_ = false;
  bool skipped_ = false;
  std::string message_;
};

TEST(StudySlurmE2eTest, ArrayJobMatchesTheLocalWorkers) {
  ASSERT_TRUE(fs::exists(PERCH_BINARY)) << PERCH_BINARY;
  ::setenv("PERCH_EXECUTABLE", PERCH_BINARY, 1);
  const fs::path dir = test::MakeTempDir();
  SingleNodeCluster cluster(dir / "cluster");
  if (cluster.skipped()) GTEST_SKIP() << "no single-node Slurm cluster here: " << cluster.message();
  ASSERT_TRUE(cluster.started()) << cluster.message();
  ::setenv("SLURM_CONF", (dir / "cluster" / "slurm.conf").c_str(), 1);

  const fs::path configs = test::SourceDir() / "configs";
  std::ofstream(dir / "spec.yaml")
      << "name: slurm\nflights:\n  - {name: short, scenario: "
      << (configs / "sim" / "short.yaml").string() << ", duration_s: 8, seeds: [1, 2]}\n"
      << "pipelines:\n  - {name: vo, config: " << (configs / "vo.yaml").string()
      << ", set: [run.build_map=false]}\n  - {name: vio, config: "
      << (configs / "vio.yaml").string() << ", set: [run.build_map=false]}\n";
  const std::string spec = (dir / "spec.yaml").string();
  ASSERT_EQ(test::RunPerch(AddStudyCommand, "study",
                           {"run", spec, "--out", (dir / "local").string(), "-j", "2", "--quiet"}),
            kExitOk);
  ASSERT_EQ(test::RunPerch(AddStudyCommand, "study",
                           {"run", spec, "--out", (dir / "slurm").string(), "--scheduler", "slurm",
                            "--wait", "--quiet"}),
            kExitOk);
  EXPECT_TRUE(fs::exists(dir / "slurm" / "slurm" / "1" / "task-4.out"));
  for (const auto& cell : test::ReadJson(dir / "local" / "study.json")["cells"]) {
    const std::string id = cell["id"];
    const fs::path local = dir / "local" / "cells" / id / "run" / "trajectory_keyframes.tum";
    const fs::path slurm = dir / "slurm" / "cells" / id / "run" / "trajectory_keyframes.tum";
    ASSERT_TRUE(fs::exists(slurm)) << id;
    EXPECT_EQ(test::ReadText(local), test::ReadText(slurm)) << id;
  }
  const auto ate_rows = [](const fs::path& study) {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& row : test::ReadJson(study / "results" / "summary.json")) {
      if (row["metric"] == "keyframe_ate_m") rows.push_back(row);
    }
    return rows;
  };
  EXPECT_EQ(ate_rows(dir / "local"), ate_rows(dir / "slurm"));
  EXPECT_EQ(ate_rows(dir / "slurm").size(), 2u);
}

}  // namespace
}  // namespace perch::tools
