#include "tests/support/test_data.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <string>

namespace perch::test {

std::filesystem::path SharedDataDir() {
  if (const char* env = std::getenv("PERCH_SHARED_DATA"); env != nullptr && *env != '\0') {
    return env;
  }
  return std::filesystem::path(PERCH_DEFAULT_SHARED_DATA).lexically_normal();
}

std::filesystem::path FindSharedData(const std::string& relative) {
  const std::filesystem::path path = SharedDataDir() / relative;
  return std::filesystem::exists(path) ? path : std::filesystem::path();
}

std::filesystem::path SourceDir() { return PERCH_SOURCE_DIR; }

namespace {

// Removes earlier runs' folders of this test whose process is gone.
void RemoveStaleRuns(const std::filesystem::path& tmp, const std::string& name) {
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(tmp, error)) {
    const std::string folder = entry.path().filename().string();
    if (folder.rfind(name + "_", 0) != 0) continue;
    const std::string pid = folder.substr(name.size() + 1);
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH) {
      std::filesystem::remove_all(entry.path(), error);
    }
  }
}

}  // namespace

std::filesystem::path MakeTempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = "perch_test";
  if (info != nullptr) {
    name += std::string("_") + info->test_suite_name() + "_" + info->name();
  }
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const std::filesystem::path tmp = std::filesystem::temp_directory_path();
  RemoveStaleRuns(tmp, name);
  // The process id keeps test runs of several checkouts at once apart.
  const std::filesystem::path dir = tmp / (name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace perch::test
