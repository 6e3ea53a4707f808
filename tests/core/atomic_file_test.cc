#include "core/atomic_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::core {
namespace {

std::string Read(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

size_t CountFiles(const std::filesystem::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFileTest, WritesAndReplaces) {
  const auto dir = test::MakeTempDir();
  WriteFileAtomic(dir / "a.txt", "first");
  WriteFileAtomic(dir / "a.txt", "second");
  EXPECT_EQ(Read(dir / "a.txt"), "second");
  EXPECT_EQ(CountFiles(dir), 1u);
}

TEST(AtomicFileTest, UncommittedWriterLeavesOldFileAndNoTemporary) {
  const auto dir = test::MakeTempDir();
  WriteFileAtomic(dir / "a.txt", "old");
  {
    AtomicFileWriter writer(dir / "a.txt");
    writer.stream() << "half-written";
    EXPECT_EQ(CountFiles(dir), 2u);  // the temporary exists while writing
  }
  EXPECT_EQ(Read(dir / "a.txt"), "old");
  EXPECT_EQ(CountFiles(dir), 1u);
}

std::string WriteError(const std::filesystem::path& path) {
  try {
    WriteFileAtomic(path, "x");
  } catch (const OutputError& e) {
    return e.what();
  }
  return "no error";
}

// The messages name the file the user asked for, never the `.tmp.PID` temporary.
TEST(AtomicFileTest, WriteErrorsNameTheTargetFile) {
  const auto dir = test::MakeTempDir();
  const auto missing = dir / "no" / "such" / "dir.txt";
  EXPECT_EQ(WriteError(missing),
            "cannot write " + missing.string() + ": No such file or directory");
  std::filesystem::create_directory(dir / "taken.json");
  EXPECT_EQ(WriteError(dir / "taken.json"),
            "cannot write " + (dir / "taken.json").string() + ": it is a folder");
}

TEST(AtomicFileTest, FullDiskIsReportedAndFinalNameNotCreated) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "/dev/full not available";
  // /dev/full fails every write with ENOSPC. Putting it where the writer's temporary goes
  // simulates a full disk; Commit must throw and leave no file under the final name.
  const auto dir = test::MakeTempDir();
  const auto target = dir / "out.bin";
  auto tmp = target;
  tmp += ".tmp." + std::to_string(::getpid());
  std::filesystem::create_symlink("/dev/full", tmp);
  AtomicFileWriter writer(target, true);
  writer.stream() << std::string(1 << 16, 'x');
  EXPECT_THROW(writer.Commit(), OutputError);
  EXPECT_FALSE(std::filesystem::exists(target));
}

}  // namespace
}  // namespace perch::core
