#include "core/image_io.h"

#include <cstdint>
#include <opencv2/imgcodecs.hpp>
#include <string_view>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"

namespace perch::core {

void WriteImageAtomic(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<uint8_t> buffer;
  if (!cv::imencode(path.extension().string(), image, buffer)) {
    throw OutputError(path.string() + ": cannot encode the image");
  }
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(buffer.data()), buffer.size()));
}

}  // namespace perch::core
