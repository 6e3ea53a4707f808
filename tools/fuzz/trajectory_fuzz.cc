// TUM, EuRoC and KITTI trajectory readers, each format forced and detected.

#include "core/trajectory_io.h"
#include "tools/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using perch::core::TrajectoryFormat;
  const std::filesystem::path txt = perch::fuzz::WriteInput(data, size, "trajectory.txt");
  const std::filesystem::path csv = perch::fuzz::WriteInput(data, size, "trajectory.csv");
  for (const TrajectoryFormat format : {TrajectoryFormat::kAuto, TrajectoryFormat::kTum,
                                        TrajectoryFormat::kKitti, TrajectoryFormat::kEuroc}) {
    perch::core::TrajectoryReadOptions options;
    options.format = format;
    options.max_rejected_fraction = 1.0;  // read every row, whatever the others hold
    perch::fuzz::ExpectInputErrorOrSuccess([&] { perch::core::ReadTrajectory(txt, options); });
  }
  perch::fuzz::ExpectInputErrorOrSuccess([&] { perch::core::ReadTrajectory(csv, {}); });
  return 0;
}
