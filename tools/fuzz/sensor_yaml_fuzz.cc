// sensor.yaml of a camera and of an IMU.

#include "core/sensor_yaml.h"
#include "tools/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path yaml = perch::fuzz::WriteInput(data, size, "sensor.yaml");
  perch::fuzz::ExpectInputErrorOrSuccess([&] { perch::core::ReadCameraYaml(yaml, "cam0"); });
  perch::fuzz::ExpectInputErrorOrSuccess([&] { perch::core::ReadImuYaml(yaml); });
  return 0;
}
