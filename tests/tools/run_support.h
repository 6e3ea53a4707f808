#pragma once
// Runs `perch simulate` and `perch run` in-process for the end-to-end tests.

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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

inline nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

}  // namespace perch::test
