#include "core/input_file.h"

#include <cerrno>
#include <cstring>
#include <system_error>

#include "core/error.h"

namespace perch::core {

std::ifstream OpenInputFile(const std::filesystem::path& path, std::ios::openmode mode) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw InputError(path.string() + ": is a folder, not a file");
  }
  errno = 0;
  std::ifstream stream(path, mode | std::ios::in);
  if (!stream) {
    throw InputError("cannot open " + path.string() + ": " +
                     (errno != 0 ? std::strerror(errno) : "unknown error"));
  }
  return stream;
}

}  // namespace perch::core
