// The EuRoC tables: IMU, ground truth and camera data.csv (with its path checks).

#include "core/euroc_dataset.h"
#include "core/euroc_streams.h"
#include "tools/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace perch::core;
  const std::filesystem::path csv = perch::fuzz::WriteInput(data, size, "cam0/data.csv");
  perch::fuzz::ExpectInputErrorOrSuccess([&] {
    ImuCsvReader imu(csv);
    ImuSample sample;
    while (imu.Next(&sample)) {
    }
  });
  perch::fuzz::ExpectInputErrorOrSuccess([&] {
    GroundTruthCsvReader ground_truth(csv);
    GroundTruthState state;
    while (ground_truth.Next(&state)) {
    }
  });
  perch::fuzz::ExpectInputErrorOrSuccess([&] {
    CameraCsvReader camera(csv.parent_path(), /*check_image_files=*/true);
    int64_t t_ns = 0;
    std::filesystem::path image;
    while (camera.Next(&t_ns, &image)) {
    }
  });
  return 0;
}
