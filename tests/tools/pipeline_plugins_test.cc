// A fake tracker and a fake measurement producer plugged into the pipeline through
// FrontendParts, without any change to tools/: the seams of tools/pipeline.h.

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "frontend/visual/stereo_images.h"
#include "tools/pipeline.h"

namespace perch::tools {
namespace {

constexpr int64_t kFramePeriodNs = 50'000'000;
constexpr int kKeyframeEvery = 4;

core::SE3d TruePose(int64_t t_ns) {
  return core::SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1e-9 * t_ns, 0.0, 5.0));
}

// Tracks with a 10 % scale error, a keyframe every kKeyframeEvery frames, no landmarks.
class FakeTracker final : public frontend::Tracker {
 public:
  std::string name() const override { return "fake"; }
  void SetInitialPose(const core::SE3d&) override {}
  frontend::FrameResult ProcessFrame(const frontend::FrameInput& input) override {
    frontend::FrameResult result;
    result.t_ns = input.t_ns;
    const core::SE3d truth = TruePose(input.t_ns);
    result.T_world_body = core::SE3d(truth.quaternion(), 1.1 * truth.translation());
    result.is_keyframe = frames_++ % kKeyframeEvery == 0;
    result.status =
        frames_ == 1 ? frontend::TrackingStatus::kInitialized : frontend::TrackingStatus::kTracking;
    result.timings = {{"fake stage", 0.5}};
    if (result.is_keyframe) {
      result.keyframe_reason = "every_4th";
      result.observations = core::KeyframeObservations{input.t_ns, {}};
      keyframes_[input.t_ns] = result.T_world_body;
    }
    return result;
  }
  void UpdateFromBackend(const frontend::BackendUpdate& update) override {
    ++updates_;
    for (const auto& [t_ns, pose] : update.T_world_body_by_t_ns) {
      if (keyframes_.count(t_ns)) keyframes_[t_ns] = pose;
    }
  }
  std::map<int64_t, core::SE3d> KeyframePoses() const override { return keyframes_; }

  int updates_ = 0;

 private:
  int frames_ = 0;
  std::map<int64_t, core::SE3d> keyframes_;
};

// Measures the true motion since the previous keyframe, precisely.
class FakeProducer final : public frontend::MeasurementProducer {
 public:
  explicit FakeProducer(std::vector<int64_t>* finals) : finals_(finals) {}
  std::string name() const override { return "fake"; }
  bool needs_dense_cloud() const override { return false; }
  std::string log_header() const override { return "#timestamp [ns],from [ns]"; }
  frontend::ProducedMeasurements Produce(const frontend::KeyframeData& keyframe) override {
    EXPECT_EQ(keyframe.cloud_cam, nullptr);
    EXPECT_TRUE(keyframe.T_world_body->count(keyframe.t_ns));
    frontend::ProducedMeasurements out;
    out.timings = {{"", 1.0}};
    if (previous_) {
      core::RelativePoseMeasurement m;
      m.t_from_ns = *previous_;
      m.t_to_ns = keyframe.t_ns;
      m.T_from_to = TruePose(*previous_).inverse() * TruePose(keyframe.t_ns);
      m.information = Eigen::Matrix<double, 6, 6>::Identity() * 1e8;
      out.relative_poses.push_back(m);
      out.outcomes.push_back("measured");
      out.log_rows.push_back(std::to_string(keyframe.t_ns) + "," + std::to_string(*previous_));
    }
    previous_ = keyframe.t_ns;
    return out;
  }
  void KeyframeRejected(int64_t) override { ADD_FAILURE() << "no keyframe should be rejected"; }
  void KeyframeFinal(int64_t t_ns, const core::SE3d&) override { finals_->push_back(t_ns); }

 private:
  std::optional<int64_t> previous_;
  std::vector<int64_t>* finals_;
};

core::StereoRigCalibration Rig() {
  core::StereoRigCalibration rig;
  for (core::CameraCalibration* camera : {&rig.left, &rig.right}) {
    camera->width = 64;
    camera->height = 48;
    camera->rate_hz = 20.0;
    camera->fx = camera->fy = 50.0;
    camera->cx = 32.0;
    camera->cy = 24.0;
  }
  rig.left.name = "cam0";
  rig.right.name = "cam1";
  rig.right.T_body_cam = core::SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1, 0, 0));
  rig.imu.rate_hz = 200.0;
  return rig;
}

TEST(PipelinePluginsTest, FakeTrackerAndProducerDriveTheWindow) {
  PipelineConfig config;
  config.run.build_map = false;
  config.run.gyro_rotation_prior = false;
  config.backend.factors.imu.enabled = false;
  FrontendParts parts;
  auto tracker = std::make_unique<FakeTracker>();
  FakeTracker* fake_tracker = tracker.get();
  parts.tracker = std::move(tracker);
  std::vector<int64_t> finals;
  parts.producers.push_back(std::make_unique<FakeProducer>(&finals));
  Pipeline pipeline(config, Rig(), {}, std::move(parts));

  frontend::StereoImages images;
  images.rectified = true;
  constexpr int kFrames = 80;
  for (int i = 0; i < kFrames; ++i)
    pipeline.ProcessFrame(1'000'000'000 + i * kFramePeriodNs, images);
  pipeline.Finish();

  const int keyframes = kFrames / kKeyframeEvery;
  ASSERT_EQ(static_cast<int>(pipeline.keyframes().size()), keyframes);
  EXPECT_EQ(pipeline.frames().size(), static_cast<size_t>(kFrames));
  // The producer's true relative poses correct the tracker's scale error: from the first
  // keyframe (held by the pose prior where the tracker put it) the keyframes move as the
  // truth does, where the tracker moved them 10 % too far.
  const core::StampedPose& first = pipeline.keyframes().front();
  for (const core::StampedPose& k : pipeline.keyframes()) {
    const Eigen::Vector3d moved = k.T_world_body.translation() - first.T_world_body.translation();
    const Eigen::Vector3d truth =
        TruePose(k.t_ns).translation() - TruePose(first.t_ns).translation();
    EXPECT_LT((moved - truth).norm(), 1e-3) << k.t_ns;
  }
  // Frames keep the tracker's online poses.
  const core::StampedPose& last = pipeline.frames().back();
  EXPECT_NEAR(last.T_world_body.translation().x(), 1.1 * TruePose(last.t_ns).translation().x(),
              1e-9);
  EXPECT_GT(fake_tracker->updates_, keyframes / 2);
  EXPECT_EQ(static_cast<int>(finals.size()), keyframes - config.backend.window.size);

  const PipelineCounters& counters = pipeline.counters();
  EXPECT_EQ(counters.keyframes, keyframes);
  EXPECT_EQ(counters.keyframe_reasons.at("every_4th"), keyframes);
  EXPECT_EQ(counters.producer_outcomes.at("fake").at("measured"), keyframes - 1);
  ASSERT_EQ(pipeline.producer_logs().size(), 1u);
  EXPECT_EQ(pipeline.producer_logs()[0].name, "fake");
  EXPECT_EQ(static_cast<int>(pipeline.producer_logs()[0].rows.size()), keyframes - 1);
  std::vector<std::string> stages;
  for (const auto& [stage, summary] : pipeline.timings().Summaries()) stages.push_back(stage);
  EXPECT_NE(std::find(stages.begin(), stages.end(), "frontend: fake stage"), stages.end());
  EXPECT_NE(std::find(stages.begin(), stages.end(), "fake"), stages.end());
}

}  // namespace
}  // namespace perch::tools
