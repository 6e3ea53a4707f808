#pragma once
// The keyframe measurement stream of a run: what the frontends gave the backend, recorded
// once by `perch run` (run.record_measurements) so that `perch smooth` can rebuild the
// factor graph many ways without re-running the frontends. On disk (docs/measurements.md,
// format version 2), in RUN_DIR/measurements/:
//   manifest.json  format and version, the rig the backend models (the rectified
//                  cameras), counts, provenance (dataset, config)
//   keyframes.bin  per accepted keyframe, in time order: its backend input (observations,
//                  new landmarks, IMU segment, relative poses, pose guess) and the run's
//                  estimate of its state before batch smoothing (the batch's initial value)
// Readers throw core::InputError naming the file (and the byte offset) of anything
// malformed; nothing they return is partially read.

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "backend/keyframe_input.h"
#include "backend/states.h"
#include "core/calibration.h"

namespace perch::tools {

inline constexpr int kMeasurementsVersion = 2;

struct RecordedKeyframe {
  backend::KeyframeInput input;
  // The run's estimate before batch smoothing (the window's, leveled): the batch's initial
  // value; absent when the run had none.
  std::optional<backend::KeyframeState> estimate;
};

struct RecordedMeasurements {
  core::StereoRigCalibration rig;                        // as the backend models it (rectified)
  std::vector<RecordedKeyframe> keyframes;               // strictly increasing t_ns
  nlohmann::json provenance = nlohmann::json::object();  // informational only
};

// Writes manifest.json and keyframes.bin into `dir` (created if needed), atomically per file.
void WriteRecordedMeasurements(const std::filesystem::path& dir,
                               const RecordedMeasurements& measurements);
RecordedMeasurements ReadRecordedMeasurements(const std::filesystem::path& dir);

// keyframes.bin's bytes; `name` labels errors.
std::string EncodeKeyframes(const std::vector<RecordedKeyframe>& keyframes);
std::vector<RecordedKeyframe> DecodeKeyframes(std::string_view bytes, const std::string& name);

// The rig as JSON (doubles round-trip exactly) and back; throws core::InputError.
nlohmann::json RigJson(const core::StereoRigCalibration& rig);
core::StereoRigCalibration RigFromJson(const nlohmann::json& json);

}  // namespace perch::tools
