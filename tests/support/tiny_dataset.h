#pragma once
// A small EuRoC dataset of 8x6 black stereo images for tests of the dataset checks, which
// tests then break (delete images, cut tables, write garbage) to see the exact message.

#include <cstdint>
#include <filesystem>

namespace perch::test {

constexpr int64_t kTinyT0Ns = 1'000'000'000'000;
constexpr int64_t kTinyFramePeriodNs = 50'000'000;  // 20 Hz
constexpr int64_t kTinyImuPeriodNs = 5'000'000;     // 200 Hz

// The sensor.yaml files of cam0, cam1 (8x6 px, 20 Hz, 0.12 m baseline) and imu0 (200 Hz),
// with the cameras' data/ folders.
void WriteTinyCalibration(const std::filesystem::path& mav0);

// `frames` stereo pairs from kTinyT0Ns (images <t>.png) and `imu_rows` IMU rows, at the
// rates their sensor.yaml files give; no ground truth. Returns the mav0 folder.
std::filesystem::path WriteTinyDataset(const std::filesystem::path& dir, int frames, int imu_rows);

}  // namespace perch::test
