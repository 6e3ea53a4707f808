#include "mapping/ply_io.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::mapping {
namespace {

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string ErrorOf(const std::filesystem::path& path) {
  try {
    ReadPointCloud(path);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(PlyIoTest, BinaryRoundTripWithAndWithoutColors) {
  const auto dir = test::MakeTempDir();
  const PointCloud cloud = {{1.5f, -2.0f, 3.25f}, {0.0f, 1e-3f, -7.0f}};
  const std::vector<Rgb> colors = {{{255, 0, 10}}, {{1, 2, 3}}};
  WritePly(dir / "plain.ply", cloud);
  WritePly(dir / "colored.ply", cloud, &colors);
  std::vector<Rgb> read_colors = {{{9, 9, 9}}};
  EXPECT_EQ(ReadPly(dir / "plain.ply", &read_colors), cloud);
  EXPECT_TRUE(read_colors.empty());
  EXPECT_EQ(ReadPly(dir / "colored.ply", &read_colors), cloud);
  EXPECT_EQ(read_colors, colors);
  EXPECT_EQ(ReadPointCloud(dir / "colored.ply"), cloud);
  WritePly(dir / "empty.ply", PointCloud());
  EXPECT_TRUE(ReadPly(dir / "empty.ply").empty());
}

TEST(PlyIoTest, ReadsAsciiAndBigEndianWithOtherPropertiesAndFaces) {
  const auto dir = test::MakeTempDir();
  WriteText(dir / "ascii.ply",
            "ply\nformat ascii 1.0\ncomment test\nelement vertex 2\nproperty float nx\n"
            "property double x\nproperty double y\nproperty double z\nelement face 1\n"
            "property list uchar int vertex_indices\nend_header\n"
            "0 1 2 3\n0 4 5 6\n3 0 1 1\n");
  EXPECT_EQ(ReadPly(dir / "ascii.ply"), (PointCloud{{1, 2, 3}, {4, 5, 6}}));
  // Big endian: a face element first (lists), then vertices with a uchar before x y z.
  std::string data =
      "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list uchar int idx\n"
      "element vertex 1\nproperty uchar flag\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  data += std::string("\x02\x00\x00\x00\x01\x00\x00\x00\x02", 9);
  data += '\x07';
  for (const float value : {1.0f, -2.5f, 8.0f}) {
    char bytes[4];
    std::memcpy(bytes, &value, 4);
    for (int i = 3; i >= 0; --i) data += bytes[i];
  }
  WriteText(dir / "big.ply", data);
  EXPECT_EQ(ReadPly(dir / "big.ply"), (PointCloud{{1.0f, -2.5f, 8.0f}}));
}

TEST(PlyIoTest, ReadsBinaryPcdWithOtherFields) {
  const auto dir = test::MakeTempDir();
  std::string data =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS intensity x y z rgb\nSIZE 2 4 4 8 4\nTYPE U F F F U\n"
      "COUNT 1 1 1 1 1\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA binary\n";
  const uint16_t intensity = 7;
  const float x = 1.5f, y = -2.0f;
  const double z = 3.25;
  const uint32_t rgb = 0;
  data.append(reinterpret_cast<const char*>(&intensity), 2);
  data.append(reinterpret_cast<const char*>(&x), 4);
  data.append(reinterpret_cast<const char*>(&y), 4);
  data.append(reinterpret_cast<const char*>(&z), 8);
  data.append(reinterpret_cast<const char*>(&rgb), 4);
  WriteText(dir / "cloud.pcd", data);
  EXPECT_EQ(ReadPointCloud(dir / "cloud.pcd"), (PointCloud{{1.5f, -2.0f, 3.25f}}));
}

TEST(PlyIoTest, ReadsAsciiPcd) {
  const auto dir = test::MakeTempDir();
  WriteText(dir / "cloud.pcd",
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3\n-1 0.5 4\n");
  EXPECT_EQ(ReadPointCloud(dir / "cloud.pcd"), (PointCloud{{1, 2, 3}, {-1, 0.5f, 4}}));
}

TEST(PlyIoTest, BadFilesNameTheProblem) {
  const auto dir = test::MakeTempDir();
  const std::string p = (dir / "x.ply").string();
  EXPECT_EQ(ErrorOf(dir / "missing.ply"),
            "cannot open " + (dir / "missing.ply").string() + ": No such file or directory");
  EXPECT_EQ(ErrorOf(dir / "missing.pcd"),
            "cannot open " + (dir / "missing.pcd").string() + ": No such file or directory");
  std::filesystem::create_directory(dir / "folder.ply");
  EXPECT_EQ(ErrorOf(dir / "folder.ply"),
            (dir / "folder.ply").string() + ": is a folder, not a file");
  EXPECT_EQ(
      ErrorOf(dir / "cloud.xyz"),
      (dir / "cloud.xyz").string() + ": unknown point cloud format '.xyz' (expected .ply or .pcd)");
  WriteText(dir / "x.ply", "hello\n");
  EXPECT_EQ(ErrorOf(dir / "x.ply"), p + ": not a PLY file");
  WriteText(dir / "x.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n");
  EXPECT_EQ(ErrorOf(dir / "x.ply"), p + ": the vertex element lacks x, y or z");
  WriteText(dir / "x.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nend_header\n123456789012");
  EXPECT_EQ(ErrorOf(dir / "x.ply"),
            p + ": the file ends inside element 'vertex' (expected 3 items)");
  WriteText(dir / "x.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n");
  EXPECT_EQ(ErrorOf(dir / "x.ply"), p + ": bad property line 'property half x'");
  WriteText(dir / "x.ply", "ply\nelement vertex 1\n");
  EXPECT_EQ(ErrorOf(dir / "x.ply"), p + ": the header has no 'end_header'");
  const std::string q = (dir / "x.pcd").string();
  WriteText(dir / "x.pcd", "garbage\n");
  EXPECT_EQ(ErrorOf(dir / "x.pcd"), q + ": not a PCD file (unexpected header line 'garbage')");
  WriteText(dir / "x.pcd",
            "FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nPOINTS 1\nDATA ascii\n1 2\n");
  EXPECT_EQ(ErrorOf(dir / "x.pcd"), q + ": the PCD file has no x, y and z fields");
  WriteText(dir / "x.pcd",
            "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 3\nDATA binary\n" +
                std::string(20, '\0'));
  EXPECT_EQ(ErrorOf(dir / "x.pcd"), q + ": the file ends after 1 of 3 points");
  WriteText(dir / "x.pcd",
            "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1\n"
            "DATA binary_compressed\n");
  EXPECT_EQ(ErrorOf(dir / "x.pcd"),
            q + ": DATA binary_compressed is not supported (expected ascii or binary)");
}

}  // namespace
}  // namespace perch::mapping
