// The keyframes.bin decoder of recorded measurements (tools/recorded_measurements.h).

#include <string_view>

#include "tools/fuzz/fuzz_input.h"
#include "tools/recorded_measurements.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  perch::fuzz::ExpectInputErrorOrSuccess(
      [&] { perch::tools::DecodeKeyframes(bytes, "keyframes.bin"); });
  return 0;
}
