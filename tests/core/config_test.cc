#include "core/config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "tests/support/test_data.h"

namespace perch::core {
namespace {

enum class Solver { kDense, kSparse };

struct SolverConfig {
  Solver type = Solver::kDense;
  int max_iterations = 8;
  template <class V>
  void Visit(V& v) {
    v.Choice("type", type, {{"dense", Solver::kDense}, {"sparse", Solver::kSparse}});
    v("max_iterations", max_iterations);
  }
  void Validate() const {
    RequireConfig(max_iterations > 0, "max_iterations",
                  "must be positive (got " + std::to_string(max_iterations) + ")");
  }
};

struct WindowConfig {
  int window_size = 10;
  double huber_sigmas = 2.0;
  bool marginalize = true;
  int64_t period_ns = 50'000'000;
  std::string name = "vio";
  std::vector<double> lengths_m = {1.0, 2.0};
  SolverConfig solver;
  template <class V>
  void Visit(V& v) {
    v("window_size", window_size);
    v("huber_sigmas", huber_sigmas);
    v("marginalize", marginalize);
    v("period_ns", period_ns);
    v("name", name);
    v("lengths_m", lengths_m);
    v("solver", solver);
  }
  void Validate() const {
    RequireConfig(window_size >= 2, "window_size",
                  "must be at least 2 (got " + std::to_string(window_size) + ")");
    ValidateSection("solver", solver);
  }
};

WindowConfig Load(const std::string& yaml) {
  WindowConfig config;
  ApplyConfigYaml(yaml, "test.yaml", &config);
  return config;
}

std::string LoadError(const std::string& yaml) {
  try {
    Load(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ConfigTest, ReadsValuesAndKeepsDefaults) {
  const WindowConfig config =
      Load("window_size: 7\nmarginalize: false\nlengths_m: [0.5, 3]\nsolver:\n  type: sparse\n");
  EXPECT_EQ(config.window_size, 7);
  EXPECT_FALSE(config.marginalize);
  EXPECT_EQ(config.lengths_m, (std::vector<double>{0.5, 3.0}));
  EXPECT_EQ(config.solver.type, Solver::kSparse);
  EXPECT_EQ(config.solver.max_iterations, 8);
  EXPECT_DOUBLE_EQ(config.huber_sigmas, 2.0);
  EXPECT_EQ(config.name, "vio");
}

TEST(ConfigTest, EmptyDocumentAndEmptySectionKeepDefaults) {
  EXPECT_EQ(Load("").window_size, 10);
  EXPECT_EQ(Load("solver:\n").solver.max_iterations, 8);
}

TEST(ConfigTest, UnknownKeySuggestsNearest) {
  EXPECT_EQ(LoadError("window_size: 5\nwindw_size: 4\n"),
            "test.yaml:2:1: windw_size: unknown key (did you mean 'window_size'?)");
  EXPECT_EQ(LoadError("solver:\n  max_iteration: 3\n"),
            "test.yaml:2:3: solver.max_iteration: unknown key (did you mean 'max_iterations'?)");
}

TEST(ConfigTest, UnknownKeyWithoutCloseMatchListsValidKeys) {
  EXPECT_EQ(LoadError("solver:\n  zzzzzzzz: 1\n"),
            "test.yaml:2:3: solver.zzzzzzzz: unknown key (valid keys: max_iterations, type)");
}

TEST(ConfigTest, WrongTypesNameKeyAndPosition) {
  EXPECT_EQ(LoadError("window_size: 2.5\n"),
            "test.yaml:1:14: window_size: expected an integer, got '2.5'");
  EXPECT_EQ(LoadError("huber_sigmas: abc\n"),
            "test.yaml:1:15: huber_sigmas: expected a finite number, got 'abc'");
  EXPECT_EQ(LoadError("huber_sigmas: .nan\n"),
            "test.yaml:1:15: huber_sigmas: expected a finite number, got '.nan'");
  EXPECT_EQ(LoadError("marginalize: maybe\n"),
            "test.yaml:1:14: marginalize: expected true or false, got 'maybe'");
  EXPECT_EQ(LoadError("solver: 3\n"), "test.yaml:1:9: solver: expected a mapping, got a scalar");
  EXPECT_EQ(LoadError("lengths_m: [1, x]\n"),
            "test.yaml:1:16: lengths_m[1]: expected a finite number, got 'x'");
  EXPECT_EQ(LoadError("solver:\n  type: qr\n"),
            "test.yaml:2:9: solver.type: expected one of dense, sparse, got 'qr'");
}

TEST(ConfigTest, ValidationErrorsPointAtTheValue) {
  EXPECT_EQ(LoadError("window_size: 1\n"),
            "test.yaml:1:14: window_size: must be at least 2 (got 1)");
  EXPECT_EQ(LoadError("solver:\n  max_iterations: 0\n"),
            "test.yaml:2:19: solver.max_iterations: must be positive (got 0)");
}

TEST(ConfigTest, InvalidYamlAndNonMappingRoot) {
  EXPECT_NE(LoadError("a: [1, 2\n").find("test.yaml:"), std::string::npos);
  EXPECT_NE(LoadError("a: [1, 2\n").find("invalid YAML"), std::string::npos);
  EXPECT_EQ(LoadError("- 1\n- 2\n"),
            "test.yaml:1:1: expected a mapping of keys at the top level, got a list");
}

TEST(ConfigTest, WrittenConfigReadsBackIdentically) {
  WindowConfig config;
  config.window_size = 12;
  config.huber_sigmas = 0.1 + 0.2;  // not exactly representable: needs shortest round trip
  config.name = "name: with colon";
  config.lengths_m = {1e-9, 12345.678};
  config.solver.type = Solver::kSparse;
  const std::string yaml = ConfigToYaml(config);
  const WindowConfig read = Load(yaml);
  EXPECT_EQ(read.window_size, 12);
  EXPECT_EQ(read.huber_sigmas, config.huber_sigmas);
  EXPECT_EQ(read.name, config.name);
  EXPECT_EQ(read.lengths_m, config.lengths_m);
  EXPECT_EQ(read.solver.type, Solver::kSparse);
  EXPECT_EQ(ConfigToYaml(read), yaml);
}

TEST(ConfigTest, LoadConfigFileReportsMissingFile) {
  const auto dir = test::MakeTempDir();
  EXPECT_THROW(LoadConfigFile<WindowConfig>(dir / "missing.yaml"), InputError);
  std::ofstream(dir / "c.yaml") << "window_size: 3\n";
  EXPECT_EQ(LoadConfigFile<WindowConfig>(dir / "c.yaml").window_size, 3);
}

TEST(ConfigTest, LoadConfigSectionReadsOneSectionOnly) {
  const auto dir = test::MakeTempDir();
  std::ofstream(dir / "p.yaml") << "other: {anything: 1}\nsolver:\n  max_iterations: 4\n";
  EXPECT_EQ(LoadConfigSection<SolverConfig>(dir / "p.yaml", "solver").max_iterations, 4);
  std::ofstream(dir / "typo.yaml") << "solver:\n  max_iteration: 4\n";
  EXPECT_THROW(LoadConfigSection<SolverConfig>(dir / "typo.yaml", "solver"), ConfigError);
  std::ofstream(dir / "bad.yaml") << "solver:\n  max_iterations: 0\n";
  try {
    LoadConfigSection<SolverConfig>(dir / "bad.yaml", "solver");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:2:19: solver.max_iterations: must be positive"),
              std::string::npos)
        << e.what();
  }
}

std::string ErrorOf(const std::function<void()>& load) {
  try {
    load();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ConfigTest, ExtendsChainsOverlaysAndResolvesPathsRelativeToTheFile) {
  const auto dir = test::MakeTempDir();
  std::filesystem::create_directories(dir / "base");
  std::ofstream(dir / "base" / "a.yaml")
      << "window_size: 3\nname: a\nsolver:\n  max_iterations: 4\n";
  std::ofstream(dir / "base" / "b.yaml") << "extends: a.yaml\nname: b\n";
  std::ofstream(dir / "c.yaml") << "extends: base/b.yaml\nsolver:\n  type: sparse\n";
  const WindowConfig c = LoadConfigFile<WindowConfig>(dir / "c.yaml");
  EXPECT_EQ(c.window_size, 3);                // from a
  EXPECT_EQ(c.name, "b");                     // b over a
  EXPECT_EQ(c.solver.max_iterations, 4);      // a, inside a section c also sets
  EXPECT_EQ(c.solver.type, Solver::kSparse);  // c
  EXPECT_EQ(c.huber_sigmas, 2.0);             // default
  EXPECT_EQ(LoadConfigSection<SolverConfig>(dir / "c.yaml", "solver").max_iterations, 4);

  std::ofstream(dir / "loop1.yaml") << "extends: loop2.yaml\n";
  std::ofstream(dir / "loop2.yaml") << "extends: loop1.yaml\n";
  EXPECT_NE(
      ErrorOf([&] { LoadConfigFile<WindowConfig>(dir / "loop1.yaml"); }).find("extends itself"),
      std::string::npos);
  std::ofstream(dir / "lost.yaml") << "extends: nowhere.yaml\n";
  EXPECT_NE(ErrorOf([&] {
              LoadConfigFile<WindowConfig>(dir / "lost.yaml");
            }).find("lost.yaml: extends: " + (dir / "nowhere.yaml").string() + " not found"),
            std::string::npos);
  std::ofstream(dir / "list.yaml") << "extends: [a.yaml]\n";
  EXPECT_NE(ErrorOf([&] {
              LoadConfigFile<WindowConfig>(dir / "list.yaml");
            }).find("list.yaml:1:10: extends: expected the path of a config file"),
            std::string::npos);
  // A base whose own value is invalid is an error at its position, whatever the overlay.
  std::ofstream(dir / "bad_base.yaml") << "window_size: 1\n";
  std::ofstream(dir / "fix.yaml") << "extends: bad_base.yaml\nwindow_size: 5\n";
  EXPECT_NE(ErrorOf([&] {
              LoadConfigFile<WindowConfig>(dir / "fix.yaml");
            }).find("bad_base.yaml:1:14: window_size: must be at least 2"),
            std::string::npos);
}

TEST(ConfigTest, SetAssignmentsOverrideTheFileInOrder) {
  const auto dir = test::MakeTempDir();
  std::ofstream(dir / "c.yaml") << "window_size: 3\n";
  const WindowConfig c = LoadConfigFile<WindowConfig>(
      dir / "c.yaml", {"window_size=7", "solver.type=sparse", "lengths_m=[0.5, 4]",
                       "name=\"two words\"", "window_size=8"});
  EXPECT_EQ(c.window_size, 8);
  EXPECT_EQ(c.solver.type, Solver::kSparse);
  EXPECT_EQ(c.lengths_m, (std::vector<double>{0.5, 4.0}));
  EXPECT_EQ(c.name, "two words");
  WindowConfig defaults;
  ApplyConfigAssignments({"marginalize=false"}, &defaults);
  EXPECT_FALSE(defaults.marginalize);

  const auto error = [&](const std::string& assignment) {
    return ErrorOf([&] { LoadConfigFile<WindowConfig>(dir / "c.yaml", {assignment}); });
  };
  EXPECT_EQ(error("window_size=1"), "--set window_size=1: window_size: must be at least 2 (got 1)");
  EXPECT_EQ(error("solver.max_iteratons=3"),
            "--set solver.max_iteratons=3: solver.max_iteratons: unknown key (did you mean "
            "'max_iterations'?)");
  EXPECT_EQ(error("window_size=x"),
            "--set window_size=x: window_size: expected an integer, got 'x'");
  for (const std::string bad : {"window_size", "=3", "solver..type=dense", "a b=1", "solver.=1"}) {
    EXPECT_EQ(error(bad).rfind("--set " + bad + ": expected key.path=value", 0), 0u) << error(bad);
  }
}

struct StudyLikeConfig {
  std::vector<SolverConfig> solvers;
  template <class V>
  void Visit(V& v) {
    v("solvers", solvers);
  }
  void Validate() const {
    for (size_t i = 0; i < solvers.size(); ++i) {
      ValidateSection("solvers[" + std::to_string(i) + "]", solvers[i]);
    }
  }
};

TEST(ConfigTest, ListsOfSectionsReadWriteAndPointAtTheItem) {
  StudyLikeConfig config;
  ApplyConfigYaml("solvers:\n  - {type: sparse}\n  - max_iterations: 3\n", "s.yaml", &config);
  ASSERT_EQ(config.solvers.size(), 2u);
  EXPECT_EQ(config.solvers[0].type, Solver::kSparse);
  EXPECT_EQ(config.solvers[0].max_iterations, 8);  // item defaults
  EXPECT_EQ(config.solvers[1].max_iterations, 3);
  StudyLikeConfig again;
  ApplyConfigYaml(ConfigToYaml(config), "written", &again);
  ASSERT_EQ(again.solvers.size(), 2u);
  EXPECT_EQ(again.solvers[1].max_iterations, 3);
  const auto error = [](const std::string& yaml) {
    StudyLikeConfig c;
    try {
      ApplyConfigYaml(yaml, "s.yaml", &c);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("solvers:\n  - {max_iterations: 2}\n  - {max_iterations: 0}\n"),
            "s.yaml:3:22: solvers[1].max_iterations: must be positive (got 0)");
  EXPECT_EQ(error("solvers:\n  - {max_iteration: 2}\n"),
            "s.yaml:2:6: solvers[0].max_iteration: unknown key (did you mean 'max_iterations'?)");
  EXPECT_EQ(error("solvers: 3\n"), "s.yaml:1:10: solvers: expected a list, got a scalar");
  EXPECT_EQ(error("solvers: [3]\n"), "s.yaml:1:11: solvers[0]: expected a mapping, got a scalar");
}

TEST(ConfigTest, EditDistance) {
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(EditDistance("", "abc"), 3u);
  EXPECT_EQ(EditDistance("same", "same"), 0u);
}

}  // namespace
}  // namespace perch::core
