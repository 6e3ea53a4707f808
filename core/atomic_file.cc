#include "core/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "core/error.h"

namespace perch::core {

AtomicFileWriter::AtomicFileWriter(std::filesystem::path path, bool binary)
    : path_(std::move(path)) {
  // Errors name the file the user asked for; the temporary is an implementation detail.
  std::error_code ignored;
  if (std::filesystem::is_directory(path_, ignored)) {
    throw OutputError("cannot write " + path_.string() + ": it is a folder");
  }
  tmp_path_ = path_;
  tmp_path_ += ".tmp." + std::to_string(::getpid());
  std::ios::openmode mode = std::ios::out | std::ios::trunc;
  if (binary) mode |= std::ios::binary;
  stream_.open(tmp_path_, mode);
  if (!stream_) {
    throw OutputError("cannot write " + path_.string() + ": " + std::strerror(errno));
  }
}

AtomicFileWriter::~AtomicFileWriter() {
  if (!committed_) {
    stream_.close();
    std::error_code ignored;
    std::filesystem::remove(tmp_path_, ignored);
  }
}

void AtomicFileWriter::Commit() {
  stream_.flush();
  const bool write_ok = static_cast<bool>(stream_);
  stream_.close();
  if (!write_ok || stream_.fail()) {
    throw OutputError("write failed for " + path_.string() + " (disk full or I/O error)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp_path_, path_, ec);
  if (ec) {
    throw OutputError("cannot write " + path_.string() + ": " + ec.message());
  }
  committed_ = true;
}

void WriteFileAtomic(const std::filesystem::path& path, std::string_view contents) {
  AtomicFileWriter writer(path, /*binary=*/true);
  writer.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  writer.Commit();
}

}  // namespace perch::core
