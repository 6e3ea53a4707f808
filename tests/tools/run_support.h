#pragma once
// Runs `perch simulate` and `perch run` in-process for the end-to-end tests.

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/support/test_data.h"
#include "tools/command.h"

namespace perch::test {

// Parses `perch <command> ARGS...` and runs it with stdout captured; exceptions propagate
// (main maps them to exit codes).
inline int RunPerch(void (*add_command)(CLI::App&, tools::CommandRunner*), const char* command,
                    const std::vector<std::string>& args) {
  CLI::App app;
  tools::CommandRunner run;
  add_command(app, &run);
  std::vector<const char*> argv = {"perch", command};
  for (const std::string& arg : args) argv.push_back(arg.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
  ::testing::internal::CaptureStdout();
  try {
    const int code = run();
    ::testing::internal::GetCapturedStdout();
    return code;
  } catch (...) {
    ::testing::internal::GetCapturedStdout();
    throw;
  }
}

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// `perch simulate` of a shipped scenario (configs/sim/NAME.yaml) into `out`.
inline int SimulateScenario(const std::string& name, const std::filesystem::path& out) {
  return RunPerch(tools::AddSimulateCommand, "simulate",
                  {"--config", (SourceDir() / "configs" / "sim" / (name + ".yaml")).string(),
                   "--out", out.string(), "--quiet"});
}

inline nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

}  // namespace perch::test
