#pragma once
// Locating shared test data and scratch folders for tests.

#include <filesystem>
#include <string>

namespace perch::test {

// Folder with the real data (`../shared/data` beside the checkout, or $PERCH_SHARED_DATA).
std::filesystem::path SharedDataDir();

// Path of `relative` under SharedDataDir(), or empty if it does not exist.
std::filesystem::path FindSharedData(const std::string& relative);

// The repository root (for configs/ and other shipped files).
std::filesystem::path SourceDir();

// A fresh, empty folder unique to the running test and process; removed by a later run
// once its process is gone.
std::filesystem::path MakeTempDir();

}  // namespace perch::test

// Skips the current test with a message when shared data is missing.
#define PERCH_REQUIRE_SHARED_DATA(var, relative)                                             \
  const std::filesystem::path var = ::perch::test::FindSharedData(relative);                 \
  if (var.empty()) {                                                                         \
    GTEST_SKIP() << "shared data not found: " << (::perch::test::SharedDataDir() / relative) \
                 << " (set PERCH_SHARED_DATA to the shared/data folder)";                    \
  }
