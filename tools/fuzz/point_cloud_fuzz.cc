// PLY (ASCII and binary) and PCD point cloud readers.

#include "mapping/ply_io.h"
#include "tools/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  for (const char* name : {"cloud.ply", "cloud.pcd"}) {
    const std::filesystem::path path = perch::fuzz::WriteInput(data, size, name);
    perch::fuzz::ExpectInputErrorOrSuccess([&] { perch::mapping::ReadPointCloud(path); });
  }
  return 0;
}
