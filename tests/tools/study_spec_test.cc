// Study specs: expansion into flights, pipelines and cells; validation with positions.
#include "tools/study_spec.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

// A spec file in a fresh folder beside a scenario and a pipeline config it can name.
fs::path WriteSpec(const std::string& yaml) {
  const fs::path dir = test::MakeTempDir();
  std::ofstream(dir / "scenario.yaml") << "flight: {}\n";
  std::ofstream(dir / "pipeline.yaml") << "run: {}\n";
  std::ofstream(dir / "spec.yaml") << yaml;
  return dir / "spec.yaml";
}

std::string LoadError(const std::string& yaml) {
  const fs::path path = WriteSpec(yaml);
  try {
    LoadStudySpec(path);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    const size_t name = what.find("spec.yaml");
    return name == std::string::npos ? what : what.substr(name);
  }
  return "no error";
}

TEST(StudySpecTest, ExpandsSeedsSweepsAndRepetitionsIntoCells) {
  const fs::path path = WriteSpec(R"(name: s
flights:
  - {name: a, scenario: scenario.yaml, seeds: [7], seed_range: [1, 2], duration_s: 5}
  - {name: b, scenario: scenario.yaml, seeds: [3], set: [flight.speed=2],
     sweep: {key: flight.altitude_m, values: ["4", "8"]}}
pipelines:
  - {name: vo, config: pipeline.yaml}
  - {name: icp, config: pipeline.yaml, sweep: {key: k.x, values: ["1e-3", "1e-2"]}}
baseline: icp
repetitions: 2
)");
  const StudySpec spec = LoadStudySpec(path);
  ASSERT_EQ(spec.flights.size(), 5u);
  EXPECT_EQ(spec.flights[0].id, "a-s7");
  EXPECT_EQ(spec.flights[2].id, "a-s2");
  EXPECT_EQ(spec.flights[2].group, "a");
  EXPECT_EQ(spec.flights[2].duration_s, 5.0);
  EXPECT_EQ(spec.flights[2].scenario, path.parent_path() / "scenario.yaml");
  EXPECT_EQ(spec.flights[4].id, "b[flight.altitude_m=8]-s3");
  EXPECT_EQ(spec.flights[4].group, "b[flight.altitude_m=8]");
  EXPECT_EQ(spec.flights[4].set,
            (std::vector<std::string>{"flight.speed=2", "flight.altitude_m=8"}));
  ASSERT_EQ(spec.pipelines.size(), 3u);
  EXPECT_EQ(spec.pipelines[2].id, "icp[k.x=1e-2]");
  EXPECT_EQ(spec.pipelines[2].sweep_value, "1e-2");
  EXPECT_EQ(spec.baseline, 1);  // the first variant of the baseline entry
  ASSERT_EQ(spec.cells.size(), 5u * 3u * 2u);
  EXPECT_EQ(spec.cells[1].id, "a-s7~vo~r2");
  EXPECT_EQ(spec.cells.back().id, "b[flight.altitude_m=8]-s3~icp[k.x=1e-2]~r2");
}

TEST(StudySpecTest, RecordedDatasetsAreOneFlightEachAndMayShareAGroup) {
  const fs::path path = WriteSpec(
      "flights: [{name: d, dataset: .}, {name: e, group: g, dataset: .},\n"
      "          {name: f, group: g, dataset: .}]\n"
      "pipelines: [{name: p, config: pipeline.yaml}]\n");
  const StudySpec spec = LoadStudySpec(path);
  ASSERT_EQ(spec.flights.size(), 3u);
  EXPECT_EQ(spec.flights[0].id, "d");
  EXPECT_EQ(spec.flights[0].group, "d");
  EXPECT_EQ(spec.flights[2].id, "f");
  EXPECT_EQ(spec.flights[2].group, "g");  // summarized with e
  EXPECT_EQ(spec.cells.size(), 3u);
}

TEST(StudySpecTest, BadSpecsNameTheKeyAndPosition) {
  const std::string pipelines = "pipelines: [{name: p, config: pipeline.yaml}]\n";
  EXPECT_EQ(LoadError("flights: [{name: a, scenario: scenario.yaml}]\n" + pipelines),
            "spec.yaml: flights[0].seeds: a scenario needs seeds (seeds or seed_range)");
  EXPECT_EQ(LoadError("flights: [{name: a, dataset: ., seeds: [1]}]\n" + pipelines),
            "spec.yaml:1:30: flights[0].dataset: a recorded dataset takes no seeds, sweep, set "
            "or duration_s");
  EXPECT_EQ(LoadError("flights: [{name: a, scenario: scenario.yaml, seeds: [1, 1]}]\n" + pipelines),
            "spec.yaml:1:53: flights[0].seeds: repeated seed");
  const std::string missing =
      LoadError("flights: [{name: a, scenario: s.yaml, seeds: [1]}]\n" + pipelines);
  EXPECT_EQ(missing.rfind("flight 'a': scenario /", 0), 0u) << missing;
  EXPECT_EQ(missing.substr(missing.size() - 17), "/s.yaml not found") << missing;
  EXPECT_EQ(LoadError("flights: [{name: a, dataset: .}]\n" + pipelines + "compare: [ate]\n"),
            "spec.yaml:3:10: compare: unknown metric 'ate' (metrics: keyframe_ate_m, frame_ate_m, "
            "keyframe_ate_deg, keyframe_rpe_m, keyframe_drift_pc, processing_s, "
            "real_time_factor, max_rss_mb, landing_precision, landing_recall)");
  EXPECT_EQ(LoadError("flights: [{name: a, dataset: .}]\n" + pipelines + "baseline: q\n"),
            "spec.yaml:3:11: baseline: 'q' is not a pipeline name");
  EXPECT_EQ(LoadError("flights: [{name: a/b, dataset: .}]\n" + pipelines),
            "spec.yaml:1:18: flights[0].name: needs a name without '/', '~' or spaces");
  EXPECT_EQ(LoadError("flights: [{name: a, dataset: .}]\npipelines: [{name: p, config: p, "
                      "sweep: {key: k}}]\n"),
            "spec.yaml:2:47: pipelines[0].sweep.key: a sweep needs at least one value");
}

}  // namespace
}  // namespace perch::tools
