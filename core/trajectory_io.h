#pragma once
// Reading and writing trajectory files:
//   TUM    `t x y z qx qy qz qw`, whitespace separated, t in seconds (parsed exactly to ns)
//   EuRoC  ground-truth CSV (int ns, position, quaternion w first; see euroc_streams.h)
//   KITTI  12 numbers a row: the top 3x4 of T_world_body, row-major, no timestamps; the
//          rotation block is projected onto SO(3) and t_ns is the 0-based row number.
// Bad rows are rejected and counted (csv_reader.h), then the options decide whether the
// file is usable; too many rejected rows or an empty file throw InputError.

#include <filesystem>
#include <string_view>

#include "core/csv_reader.h"
#include "core/trajectory.h"

namespace perch::core {

enum class TrajectoryFormat { kAuto, kTum, kEuroc, kKitti };

// "auto", "tum", "euroc", "kitti".
const char* TrajectoryFormatName(TrajectoryFormat format);

struct TrajectoryReadOptions {
  TrajectoryFormat format = TrajectoryFormat::kAuto;
  double max_rejected_fraction = 0.05;
  bool strict = false;  // any rejected row is an error
};

struct LoadedTrajectory {
  Trajectory poses;
  TrajectoryFormat format = TrajectoryFormat::kTum;  // the format read, never kAuto
  bool has_timestamps = true;                        // false for KITTI: t_ns is the row number
  bool has_rotation = true;  // false for position-only ground truth (EuRoC leica0)
  RowRejects rejects;
};

// A `.csv` name or commas in the first data row mean EuRoC; otherwise 12 columns mean
// KITTI and 8 mean TUM. Throws InputError naming the file and what it found.
TrajectoryFormat DetectTrajectoryFormat(const std::filesystem::path& path);

LoadedTrajectory ReadTrajectory(const std::filesystem::path& path,
                                const TrajectoryReadOptions& options = {});

// Writes TUM atomically with exact timestamps (integer seconds and a 9-digit fraction) and
// shortest round-trip decimals, so reading the file back gives the same numbers.
void WriteTumTrajectory(const std::filesystem::path& path, const Trajectory& trajectory);

}  // namespace perch::core
