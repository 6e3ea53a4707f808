// Enforces the include table of DESIGN.md: each module folder may include only the
// project modules and third-party libraries the table allows.

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "tests/support/test_data.h"

namespace perch::test {
namespace {

struct ModuleRule {
  std::set<std::string> modules;      // project folders it may include
  std::set<std::string> third_party;  // third-party include prefixes it may use
};

// Third-party include prefixes the check knows; anything else in <> is the standard or
// system library.
const std::vector<std::string> kThirdParty = {"Eigen/",       "unsupported/Eigen",
                                              "ceres/",       "opencv2/",
                                              "pcl/",         "opengv/",
                                              "yaml-cpp/",    "glog/",
                                              "gflags/",      "CLI/",
                                              "nlohmann/",    "gtest/",
                                              "gmock/",       "benchmark/",
                                              "suitesparse/", "vtk",
                                              "flann/",       "boost/"};

std::map<std::string, ModuleRule> DesignRules() {
  const std::set<std::string> base = {"Eigen/", "glog/"};
  auto with = [&](std::set<std::string> extra) {
    extra.insert(base.begin(), base.end());
    return extra;
  };
  // core may use OpenCV core/imgproc/imgcodecs/calib3d (imgproc for remap in stereo
  // rectification) and yaml-cpp (config and sensor.yaml loading only; see below).
  return {
      {"core",
       {{"core"},
        with({"opencv2/core", "opencv2/imgproc", "opencv2/imgcodecs", "opencv2/calib3d",
              "yaml-cpp/"})}},
      {"factors", {{"core", "factors"}, with({"ceres/"})}},
      {"backend", {{"core", "factors", "backend"}, with({"ceres/"})}},
      {"mapping", {{"core", "mapping"}, with({"opencv2/", "pcl/"})}},
      {"frontend", {{"core", "mapping", "frontend"}, with({"opencv2/", "opengv/"})}},
      {"landing", {{"core", "mapping", "landing"}, with({})}},
      {"sim", {{"core", "sim"}, with({"opencv2/"})}},
  };
}

// yaml-cpp is for config loading only: these core files may include it.
const std::set<std::string> kYamlFiles = {"core/config.cc", "core/sensor_yaml.cc"};

bool StartsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// Returns "file:line: message" for every include that breaks the rules under `root`.
std::vector<std::string> FindViolations(const std::filesystem::path& root) {
  static const std::regex kInclude(R"(^\s*#\s*include\s*([<"])([^>"]+)[>"])");
  std::vector<std::string> violations;
  for (const auto& [module, rule] : DesignRules()) {
    const auto dir = root / module;
    if (!std::filesystem::exists(dir)) continue;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
      const std::string ext = entry.path().extension().string();
      if (ext != ".h" && ext != ".cc") continue;
      const std::string rel = std::filesystem::relative(entry.path(), root).generic_string();
      std::ifstream in(entry.path());
      std::string line;
      for (int number = 1; std::getline(in, line); ++number) {
        std::smatch m;
        if (!std::regex_search(line, m, kInclude)) continue;
        const std::string target = m[2];
        const std::string where = rel + ":" + std::to_string(number) + ": ";
        if (m[1] == "\"") {
          const std::string folder = target.substr(0, target.find('/'));
          if (target.find('/') == std::string::npos || rule.modules.count(folder) == 0) {
            violations.push_back(where + module + " may not include \"" + target + "\"");
          }
          continue;
        }
        for (const std::string& prefix : kThirdParty) {
          if (!StartsWith(target, prefix)) continue;
          bool allowed = false;
          for (const std::string& ok : rule.third_party)
            allowed = allowed || StartsWith(target, ok);
          if (prefix == "yaml-cpp/" && kYamlFiles.count(rel) == 0) allowed = false;
          if (!allowed) violations.push_back(where + module + " may not include <" + target + ">");
        }
      }
    }
  }
  return violations;
}

TEST(IncludeRulesTest, SourceTreeFollowsTheDesignTable) {
  const auto violations = FindViolations(SourceDir());
  std::string all;
  for (const auto& v : violations) all += v + "\n";
  EXPECT_TRUE(violations.empty()) << all;
}

TEST(IncludeRulesTest, DetectsForbiddenIncludes) {
  const auto root = MakeTempDir();
  std::filesystem::create_directories(root / "frontend");
  std::filesystem::create_directories(root / "core");
  std::ofstream(root / "frontend" / "bad.cc") << "#include \"backend/graph.h\"\n"
                                                 "#include <ceres/ceres.h>\n"
                                                 "#include \"core/se3.h\"\n"
                                                 "#include <opencv2/core.hpp>\n";
  std::ofstream(root / "core" / "x.cc")
      << "#include <yaml-cpp/yaml.h>\n#include <pcl/point_types.h>\n";
  const auto violations = FindViolations(root);
  ASSERT_EQ(violations.size(), 4u);
  EXPECT_EQ(violations[0], "core/x.cc:1: core may not include <yaml-cpp/yaml.h>");
  EXPECT_EQ(violations[1], "core/x.cc:2: core may not include <pcl/point_types.h>");
  EXPECT_EQ(violations[2], "frontend/bad.cc:1: frontend may not include \"backend/graph.h\"");
  EXPECT_EQ(violations[3], "frontend/bad.cc:2: frontend may not include <ceres/ceres.h>");
}

}  // namespace
}  // namespace perch::test
