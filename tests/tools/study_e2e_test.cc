// perch study end to end: a small study of simulated flights runs on two workers, its
// results hold every cell, a second run computes nothing, and a lost or failed cell is
// run again (deterministically) while the finished ones are kept.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "tests/support/test_data.h"
#include "tests/tools/chromium_support.h"
#include "tests/tools/run_support.h"
#include "tools/command.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

// results/report.html's cells hold summary.json's and comparisons.json's numbers, as
// written and, when Chromium is installed, as the browser's DOM holds them; false when
// Chromium is missing.
bool ExpectReportHoldsTheSummary(const fs::path& results, const fs::path& work) {
  const std::string html = test::ReadText(results / "report.html");
  const std::vector<test::SourcedCell> cells = test::SourcedCells(html);
  EXPECT_GE(cells.size(), 2u * 9u + 11u) << "two summary rows and a comparison";
  test::ExpectCellsHoldTheJson(cells, results);
  EXPECT_NE(html.find("<img alt=\"keyframe_ate_m-short.png\" src=\"data:image/png;base64,"),
            std::string::npos);
  if (!fs::exists(test::kChromium)) return false;
  const test::ChromiumResult dom = test::RunChromium(results / "report.html", {"--dump-dom"}, work);
  EXPECT_EQ(dom.status, 0) << dom.log;
  EXPECT_EQ(test::ConsoleMessages(dom.log), std::vector<std::string>{});
  const std::vector<test::SourcedCell> shown = test::SourcedCells(dom.out);
  EXPECT_EQ(shown.size(), cells.size());
  test::ExpectCellsHoldTheJson(shown, results);
  return true;
}

class StudyE2eTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(PERCH_BINARY)) << PERCH_BINARY;
    ::setenv("PERCH_EXECUTABLE", PERCH_BINARY, 1);
  }

  static int Study(const std::vector<std::string>& args) {
    return test::RunPerch(AddStudyCommand, "study", args);
  }
};

TEST_F(StudyE2eTest, RunsResumesAndReRunsLostCells) {
  const fs::path dir = test::MakeTempDir();
  const fs::path configs = test::SourceDir() / "configs";
  std::ofstream(dir / "spec.yaml")
      << "name: e2e\n"
      << "flights:\n  - {name: short, scenario: " << (configs / "sim" / "short.yaml").string()
      << ", duration_s: 8, seeds: [1, 2]}\n"
      << "pipelines:\n"
      << "  - {name: vo, config: " << (configs / "vo.yaml").string()
      << ", set: [run.build_map=false]}\n"
      << "  - {name: window, config: " << (configs / "vo.yaml").string()
      << ", set: [run.build_map=false], sweep: {key: backend.window.size, values: ['1', '6']}}\n";
  const fs::path study = dir / "study";
  // backend.window.size=1 is refused by the config's validation: those cells fail.
  EXPECT_EQ(
      Study({"run", (dir / "spec.yaml").string(), "--out", study.string(), "-j", "2", "--quiet"}),
      kExitDegenerate);
  const nlohmann::json manifest = test::ReadJson(study / "study.json");
  ASSERT_EQ(manifest["cells"].size(), 6u);
  const fs::path good = study / "cells" / "short-s2~window[backend.window.size=6]";
  const fs::path bad = study / "cells" / "short-s1~window[backend.window.size=1]";
  ASSERT_TRUE(fs::exists(good / "cell.json"));
  EXPECT_EQ(test::ReadJson(good / "cell.json")["status"], "ok");
  const nlohmann::json failed = test::ReadJson(bad / "cell.json");
  EXPECT_EQ(failed["status"], "failed");
  EXPECT_NE(failed["error"].get<std::string>().find("backend.window.size"), std::string::npos)
      << failed["error"];

  const nlohmann::json summary = test::ReadJson(study / "results" / "summary.json");
  int rows = 0;
  for (const auto& row : summary) {
    if (row["metric"] != "keyframe_ate_m") continue;
    ++rows;
    EXPECT_EQ(row["n"], 2) << row;
    EXPECT_GT(row["mean"].get<double>(), 0.0);
    EXPECT_LT(row["mean"].get<double>(), 0.05);
  }
  EXPECT_EQ(rows, 2);  // vo and window=6; window=1 has no finished cell
  const nlohmann::json comparisons = test::ReadJson(study / "results" / "comparisons.json");
  ASSERT_EQ(comparisons.size(), 1u);
  EXPECT_EQ(comparisons[0]["pipeline"], "window[backend.window.size=6]");
  EXPECT_EQ(comparisons[0]["n"], 2);
  for (const char* png :
       {"keyframe_ate_m-short.png", "ate-over-time-short.png", "sweep-window-keyframe_ate_m.png"}) {
    EXPECT_TRUE(fs::exists(study / "results" / png)) << png;
  }
  EXPECT_TRUE(fs::exists(study / "results" / "summary.tex"));
  const bool in_browser = ExpectReportHoldsTheSummary(study / "results", dir);

  // A lost cell (a killed worker leaves no cell.json) is run again, the others are kept.
  const std::string trajectory = test::ReadText(good / "run" / "trajectory_keyframes.tum");
  const fs::path kept = study / "cells" / "short-s1~vo" / "cell.json";
  const auto kept_time = fs::last_write_time(kept);
  fs::remove(good / "cell.json");
  fs::remove_all(good / "run");
  EXPECT_EQ(Study({"run", (dir / "spec.yaml").string(), "--out", study.string(), "--quiet"}),
            kExitDegenerate);  // the refused cells fail again
  EXPECT_EQ(fs::last_write_time(kept), kept_time);
  EXPECT_EQ(test::ReadText(good / "run" / "trajectory_keyframes.tum"), trajectory);
  EXPECT_EQ(Study({"status", study.string()}), kExitOk);
  // Collecting again replaces the plots: one left from an earlier collect is gone.
  std::ofstream(study / "results" / "stale.png") << "not a plot";
  EXPECT_EQ(Study({"collect", study.string()}), kExitOk);
  EXPECT_FALSE(fs::exists(study / "results" / "stale.png"));
  EXPECT_TRUE(fs::exists(study / "results" / "keyframe_ate_m-short.png"));

  // Another spec into the same folder is refused.
  std::ofstream(dir / "other.yaml")
      << "flights: [{name: x, scenario: " << (configs / "sim" / "short.yaml").string()
      << ", seeds: [1]}]\npipelines: [{name: vo, config: " << (configs / "vo.yaml").string()
      << "}]\n";
  EXPECT_THROW(Study({"run", (dir / "other.yaml").string(), "--out", study.string()}),
               core::InputError);
  // So is a folder that is not a study's.
  EXPECT_THROW(Study({"run", (dir / "other.yaml").string(), "--out", dir.string()}),
               core::InputError);
  if (!in_browser) {
    GTEST_SKIP() << test::kChromium.string() << " is not installed: results/report.html was "
                 << "checked as written, not in a browser (scripts/install_deps.sh installs it)";
  }
}

}  // namespace
}  // namespace perch::tools
