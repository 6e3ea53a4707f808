#pragma once
// Atomic output: data goes to a temporary file in the destination folder, is flushed,
// and is renamed over the final name only when complete, so a crash or a full disk never
// leaves a half-written file under its final name.

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace perch::core {

// Streams into `<path>.tmp.<pid>`; Commit() renames it to `path`. If the writer is
// destroyed without Commit() (error, exception), the temporary file is removed.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::filesystem::path path, bool binary = false);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  std::ostream& stream() { return stream_; }
  // Flushes, checks for write errors and renames; throws OutputError on failure.
  void Commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path tmp_path_;
  std::ofstream stream_;
  bool committed_ = false;
};

// Writes `contents` to `path` atomically; throws OutputError on failure.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view contents);

}  // namespace perch::core
