#include "tools/recorded_measurements.h"

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <utility>

#include "backend/pose_constraints.h"
#include "core/atomic_file.h"
#include "core/byte_codec.h"
#include "core/config.h"
#include "core/error.h"
#include "factors/pose_manifold.h"

namespace perch::tools {
namespace {

using core::ByteReader;
using core::ByteWriter;
using Json = nlohmann::json;
namespace fs = std::filesystem;

constexpr char kMagic[8] = {'p', 'e', 'r', 'c', 'h', 'k', 'f', 's'};
constexpr const char* kFormatName = "perch-measurements";

// Smallest encodings of the repeated items, for GetCount.
constexpr size_t kImuSampleBytes = 8 + 6 * 8;
constexpr size_t kObservationBytes = 8 + 1 + 3 * 8;
constexpr size_t kNewLandmarkBytes = 8 + 12 * 8;
constexpr size_t kKeyframeBytes = 8 + 1 + 1 + 8 + 1 + 2 * 4 + 1;

void PutState(const backend::KeyframeState& s, ByteWriter* w) {
  w->PutDoubles(s.pose.data(), s.pose.size());
  w->PutDoubles(s.velocity.data(), 3);
  w->PutDoubles(s.gyro_bias.data(), 3);
  w->PutDoubles(s.accel_bias.data(), 3);
}

void PutImu(const core::ImuSegment& segment, ByteWriter* w) {
  w->Put(segment.t0_ns);
  w->Put(segment.t1_ns);
  w->PutCount(segment.samples.size());
  for (const core::ImuSample& sample : segment.samples) {
    w->Put(sample.t_ns);
    w->PutDoubles(sample.gyro.data(), 3);
    w->PutDoubles(sample.accel.data(), 3);
  }
}

// One section per pose-constraint kind, tagged with its registration index and length,
// so that adding a kind leaves the earlier sections (and older files) readable.
void PutPoseConstraints(const backend::KeyframeInput& in, ByteWriter* w) {
  const auto& kinds = backend::PoseConstraintKinds();
  w->Put(static_cast<uint8_t>(kinds.size()));
  for (size_t i = 0; i < kinds.size(); ++i) {
    ByteWriter section;
    kinds[i].encode(in, &section);
    const std::string bytes = section.Take();
    w->Put(static_cast<uint8_t>(i));
    w->PutCount(bytes.size());
    w->PutBytes(bytes);
  }
}

void GetPoseConstraints(ByteReader* r, backend::KeyframeInput* in) {
  const auto& kinds = backend::PoseConstraintKinds();
  const size_t n = r->Get<uint8_t>();
  size_t next = 0;  // sections come in registration order, each at most once
  for (size_t k = 0; k < n; ++k) {
    const size_t at = r->offset();
    const size_t index = r->Get<uint8_t>();
    if (index < next || index >= kinds.size()) {
      r->Fail(at, "pose-constraint kind " + std::to_string(index) + " (expected " +
                      std::to_string(next) + " to " + std::to_string(kinds.size() - 1) + ")");
    }
    next = index + 1;
    ByteReader section = r->Section(r->GetCount(1));
    kinds[index].decode(&section, in);
    if (!section.done()) section.Fail(section.offset(), "bytes left in the section");
  }
}

void PutKeyframe(const RecordedKeyframe& keyframe, ByteWriter* w) {
  const backend::KeyframeInput& in = keyframe.input;
  w->Put(in.t_ns);
  w->PutFlag(keyframe.estimate.has_value());
  if (keyframe.estimate) PutState(*keyframe.estimate, w);
  w->PutFlag(in.T_world_body_guess.has_value());
  if (in.T_world_body_guess) w->PutPose(*in.T_world_body_guess);
  w->Put(in.imu_time_offset_ns);
  w->PutFlag(in.imu.has_value());
  if (in.imu) PutImu(*in.imu, w);
  w->PutCount(in.observations.observations.size());
  for (const core::FeatureObservation& o : in.observations.observations) {
    w->Put(o.landmark_id);
    w->Put(static_cast<uint8_t>(o.camera_index));
    w->PutDoubles(o.uv_px.data(), 2);
    w->Put(o.sigma_px);
  }
  w->PutCount(in.new_landmarks.size());
  for (const core::NewLandmark& l : in.new_landmarks) {
    w->Put(l.id);
    w->PutDoubles(l.p_world_initial.data(), 3);
    w->PutDoubles(l.covariance.data(), 9);
  }
  PutPoseConstraints(in, w);
}

core::ImuSegment GetImu(ByteReader* r) {
  const size_t at = r->offset();
  core::ImuSegment segment;
  segment.t0_ns = r->Get<int64_t>();
  segment.t1_ns = r->Get<int64_t>();
  segment.samples.resize(r->GetCount(kImuSampleBytes));
  for (core::ImuSample& sample : segment.samples) {
    sample.t_ns = r->Get<int64_t>();
    r->GetFinite(sample.gyro.data(), 3);
    r->GetFinite(sample.accel.data(), 3);
  }
  const auto& s = segment.samples;
  bool ordered = s.size() >= 2 && s.front().t_ns == segment.t0_ns && s.back().t_ns == segment.t1_ns;
  for (size_t i = 1; ordered && i < s.size(); ++i) ordered = s[i].t_ns > s[i - 1].t_ns;
  if (!ordered) r->Fail(at, "IMU segment whose samples do not run from t0 to t1 in order");
  return segment;
}

RecordedKeyframe GetKeyframe(ByteReader* r) {
  RecordedKeyframe keyframe;
  backend::KeyframeInput& in = keyframe.input;
  in.t_ns = r->Get<int64_t>();
  in.observations.t_ns = in.t_ns;
  if (r->GetFlag()) {
    backend::KeyframeState& s = keyframe.estimate.emplace();
    s.t_ns = in.t_ns;
    s.pose = r->GetPoseArray();
    r->GetFinite(s.velocity.data(), 3);
    r->GetFinite(s.gyro_bias.data(), 3);
    r->GetFinite(s.accel_bias.data(), 3);
  }
  if (r->GetFlag()) in.T_world_body_guess = r->GetPose();
  in.imu_time_offset_ns = r->Get<int64_t>();
  if (r->GetFlag()) in.imu = GetImu(r);
  in.observations.observations.resize(r->GetCount(kObservationBytes));
  for (core::FeatureObservation& o : in.observations.observations) {
    o.landmark_id = r->Get<uint64_t>();
    const size_t at = r->offset();
    o.camera_index = r->Get<uint8_t>();
    if (o.camera_index > 1) r->Fail(at, "camera index " + std::to_string(o.camera_index));
    r->GetFinite(o.uv_px.data(), 2);
    o.sigma_px = r->GetFinite();
  }
  in.new_landmarks.resize(r->GetCount(kNewLandmarkBytes));
  for (core::NewLandmark& l : in.new_landmarks) {
    l.id = r->Get<uint64_t>();
    r->GetFinite(l.p_world_initial.data(), 3);
    r->GetFinite(l.covariance.data(), 9);
  }
  GetPoseConstraints(r, &in);
  return keyframe;
}

Json PoseJson(const core::SE3d& T) {
  const std::array<double, 7> pose = factors::PoseToArray(T);
  return Json(std::vector<double>(pose.begin(), pose.end()));
}

core::SE3d PoseFromJson(const Json& json) {
  const std::vector<double> pose = json.get<std::vector<double>>();
  if (pose.size() != 7) throw core::InputError("a pose needs 7 numbers [p, q]");
  return factors::PoseFromArray(pose.data());
}

Json CameraJson(const core::CameraCalibration& c) {
  return {{"name", c.name},
          {"width", c.width},
          {"height", c.height},
          {"rate_hz", c.rate_hz},
          {"intrinsics", {c.fx, c.fy, c.cx, c.cy}},
          {"distortion_model", static_cast<int>(c.distortion_model)},
          {"distortion", c.distortion},
          {"T_body_cam", PoseJson(c.T_body_cam)}};
}

core::CameraCalibration CameraFromJson(const Json& json) {
  core::CameraCalibration c;
  c.name = json.at("name").get<std::string>();
  c.width = json.at("width").get<int>();
  c.height = json.at("height").get<int>();
  c.rate_hz = json.at("rate_hz").get<double>();
  const std::vector<double> k = json.at("intrinsics").get<std::vector<double>>();
  if (k.size() != 4) throw core::InputError("camera intrinsics need 4 numbers [fx, fy, cx, cy]");
  c.fx = k[0], c.fy = k[1], c.cx = k[2], c.cy = k[3];
  const int model = json.at("distortion_model").get<int>();
  if (model < 0 || model > static_cast<int>(core::DistortionModel::kEquidistant)) {
    throw core::InputError("unknown distortion model " + std::to_string(model));
  }
  c.distortion_model = static_cast<core::DistortionModel>(model);
  c.distortion = json.at("distortion").get<std::vector<double>>();
  c.T_body_cam = PoseFromJson(json.at("T_body_cam"));
  return c;
}

}  // namespace

Json RigJson(const core::StereoRigCalibration& rig) {
  const core::ImuCalibration& imu = rig.imu;
  return {{"left", CameraJson(rig.left)},
          {"right", CameraJson(rig.right)},
          {"imu",
           {{"rate_hz", imu.rate_hz},
            {"gyro_noise_density", imu.gyro_noise_density},
            {"gyro_random_walk", imu.gyro_random_walk},
            {"accel_noise_density", imu.accel_noise_density},
            {"accel_random_walk", imu.accel_random_walk},
            {"T_body_imu", PoseJson(imu.T_body_imu)}}}};
}

core::StereoRigCalibration RigFromJson(const Json& json) {
  try {
    core::StereoRigCalibration rig;
    rig.left = CameraFromJson(json.at("left"));
    rig.right = CameraFromJson(json.at("right"));
    const Json& imu = json.at("imu");
    rig.imu.rate_hz = imu.at("rate_hz").get<double>();
    rig.imu.gyro_noise_density = imu.at("gyro_noise_density").get<double>();
    rig.imu.gyro_random_walk = imu.at("gyro_random_walk").get<double>();
    rig.imu.accel_noise_density = imu.at("accel_noise_density").get<double>();
    rig.imu.accel_random_walk = imu.at("accel_random_walk").get<double>();
    rig.imu.T_body_imu = PoseFromJson(imu.at("T_body_imu"));
    return rig;
  } catch (const Json::exception& e) {
    throw core::InputError(std::string("rig: ") + e.what());
  }
}

std::string EncodeKeyframes(const std::vector<RecordedKeyframe>& keyframes) {
  ByteWriter w;
  for (char c : kMagic) w.Put(c);
  w.Put(static_cast<uint32_t>(kMeasurementsVersion));
  w.PutCount(keyframes.size());
  for (const RecordedKeyframe& keyframe : keyframes) PutKeyframe(keyframe, &w);
  return w.Take();
}

std::vector<RecordedKeyframe> DecodeKeyframes(std::string_view bytes, const std::string& name) {
  ByteReader r(bytes, name);
  for (char c : kMagic) {
    if (r.Get<char>() != c) r.Fail(0, "not a perch keyframe file (bad magic)");
  }
  const uint32_t version = r.Get<uint32_t>();
  if (version != kMeasurementsVersion) {
    r.Fail(8, "format version " + std::to_string(version) + " (this perch reads " +
                  std::to_string(kMeasurementsVersion) + ")");
  }
  std::vector<RecordedKeyframe> keyframes(r.GetCount(kKeyframeBytes));
  for (size_t i = 0; i < keyframes.size(); ++i) {
    const size_t at = r.offset();
    keyframes[i] = GetKeyframe(&r);
    if (i > 0 && keyframes[i].input.t_ns <= keyframes[i - 1].input.t_ns) {
      r.Fail(at, "keyframe stamps not strictly increasing");
    }
  }
  if (!r.done()) r.Fail(r.offset(), "trailing bytes after the last keyframe");
  return keyframes;
}

void WriteRecordedMeasurements(const fs::path& dir, const RecordedMeasurements& measurements) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) throw core::OutputError("cannot create " + dir.string() + ": " + error.message());
  const std::string bytes = EncodeKeyframes(measurements.keyframes);
  core::WriteFileAtomic(dir / "keyframes.bin", bytes);
  const Json manifest = {{"format", kFormatName},
                         {"version", kMeasurementsVersion},
                         {"keyframes", measurements.keyframes.size()},
                         {"keyframes_bytes", bytes.size()},
                         {"rig", RigJson(measurements.rig)},
                         {"provenance", measurements.provenance}};
  core::WriteFileAtomic(dir / "manifest.json", manifest.dump(2) + "\n");
}

RecordedMeasurements ReadRecordedMeasurements(const fs::path& dir) {
  const fs::path manifest_path = dir / "manifest.json";
  if (!fs::exists(manifest_path)) {
    throw core::InputError(manifest_path.string() +
                           " not found (record a run with run.record_measurements: true)");
  }
  RecordedMeasurements measurements;
  size_t count = 0;
  try {
    const Json manifest = Json::parse(core::ReadTextFile(manifest_path));
    if (manifest.at("format") != kFormatName) throw core::InputError("not a perch manifest");
    const int version = manifest.at("version").get<int>();
    if (version != kMeasurementsVersion) {
      throw core::InputError("format version " + std::to_string(version) + " (this perch reads " +
                             std::to_string(kMeasurementsVersion) + ")");
    }
    count = manifest.at("keyframes").get<size_t>();
    measurements.rig = RigFromJson(manifest.at("rig"));
    if (manifest.contains("provenance")) measurements.provenance = manifest["provenance"];
  } catch (const Json::exception& e) {
    throw core::InputError(manifest_path.string() + ": " + e.what());
  } catch (const core::InputError& e) {
    throw core::InputError(manifest_path.string() + ": " + e.what());
  }
  const fs::path keyframes_path = dir / "keyframes.bin";
  measurements.keyframes =
      DecodeKeyframes(core::ReadTextFile(keyframes_path), keyframes_path.string());
  if (measurements.keyframes.size() != count) {
    throw core::InputError(keyframes_path.string() + " holds " +
                           std::to_string(measurements.keyframes.size()) +
                           " keyframes, the manifest says " + std::to_string(count));
  }
  return measurements;
}

}  // namespace perch::tools
