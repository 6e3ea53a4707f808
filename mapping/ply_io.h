#pragma once
// Point cloud files: PLY (read and write) and PCD (read).
//
// PLY: The writer emits binary little-endian PLY with float x, y, z and,
// optionally, uchar red, green, blue per vertex. The reader takes ascii and binary (either
// byte order) PLY with any scalar vertex properties, of which it reads x, y, z (float or
// double) and red, green, blue (uchar) when present; other elements (faces) are skipped.

#include <filesystem>
#include <vector>

#include "mapping/point_cloud.h"

namespace perch::mapping {

// Writes atomically; `colors`, if given, has one entry per point (CHECKed). Throws
// core::OutputError.
void WritePly(const std::filesystem::path& path, const PointCloud& cloud,
              const std::vector<Rgb>* colors = nullptr);

// Throws core::InputError naming the file and what is wrong. `colors` (optional) gets one
// entry per point, or stays empty when the file has no colors.
PointCloud ReadPly(const std::filesystem::path& path, std::vector<Rgb>* colors = nullptr);

// PCD (ascii or binary; binary_compressed is refused) with x, y, z fields of any numeric
// type. Throws core::InputError naming the file and what is wrong.
PointCloud ReadPcd(const std::filesystem::path& path);

// .ply (ReadPly) or .pcd (ReadPcd); other extensions are an InputError.
PointCloud ReadPointCloud(const std::filesystem::path& path);

}  // namespace perch::mapping
