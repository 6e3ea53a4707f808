#pragma once
// Writing an image file atomically (core/atomic_file.h), encoded by its extension (.png,
// .tiff, ...), kept apart from atomic_file.h so that its users need no OpenCV.

#include <filesystem>
#include <opencv2/core.hpp>

namespace perch::core {

// Throws OutputError when the image cannot be encoded or written.
void WriteImageAtomic(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace perch::core
