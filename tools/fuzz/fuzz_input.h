#pragma once
// Shared by the libFuzzer targets (scripts/fuzz.sh): the readers take file paths, so each
// input is written to a file in a private folder (on /dev/shm when there is one). Every
// reader must either succeed or throw core::InputError; any other exception escapes the
// target and libFuzzer reports it as a crash, as it does ASan and UBSan findings.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace perch::fuzz {

inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path base = std::filesystem::is_directory("/dev/shm")
                                           ? "/dev/shm"
                                           : std::filesystem::temp_directory_path();
    const std::filesystem::path d = base / ("perch_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Writes the input to `name` under ScratchDir() and returns its path.
inline std::filesystem::path WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  const std::filesystem::path path = ScratchDir() / name;
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

// Runs `read`; an InputError is the reader's proper answer to a bad file.
template <class Read>
void ExpectInputErrorOrSuccess(Read read) {
  try {
    read();
  } catch (const core::InputError&) {
  }
}

}  // namespace perch::fuzz
