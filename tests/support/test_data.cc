#include "tests/support/test_data.h"

#include <gtest/gtest.h>

#include <cstdlib>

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

std::filesystem::path MakeTempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = "perch_test";
  if (info != nullptr) {
    name += std::string("_") + info->test_suite_name() + "_" + info->name();
  }
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace perch::test
