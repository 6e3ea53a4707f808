// Timing of the visual frontend on the real EuRoC excerpt (752x480 stereo, 95 frames):
//   BM_StereoRectification   one raw pair -> rectified pair (core::StereoRectifier)
//   BM_VisualFrontendSequence the whole excerpt on rectified pairs; counters give per-frame
//                             medians for all frames, keyframes and non-keyframes, and stages
// OpenCV runs on one thread, as the frontend's budget is for one core. Per-frame numbers are
// thread CPU time, so that other processes on a shared machine do not inflate them; the
// stage breakdown comes from the frontend's own (wall-clock) timers.
// Data: $PERCH_EUROC_DIR, else ../shared/data/euroc/V1_01_easy_micro beside an ancestor of the
// executable (the checkout's layout).

#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>
#include <vector>

#include "core/euroc_dataset.h"
#include "core/stereo_image_loader.h"
#include "core/stereo_rectifier.h"
#include "frontend/visual/visual_frontend.h"

namespace perch {
namespace {

namespace fs = std::filesystem;

fs::path FindEuroc() {
  if (const char* dir = std::getenv("PERCH_EUROC_DIR")) return dir;
  std::error_code error;
  fs::path at = fs::canonical("/proc/self/exe", error).parent_path();
  for (; !at.empty() && at != at.root_path(); at = at.parent_path()) {
    const fs::path candidate = at / ".." / "shared" / "data" / "euroc" / "V1_01_easy_micro";
    if (fs::exists(candidate)) return candidate;
  }
  return {};
}

struct Excerpt {
  core::StereoRigCalibration rig;
  std::vector<int64_t> t_ns;
  std::vector<cv::Mat> left, right;            // raw
  std::vector<cv::Mat> left_rect, right_rect;  // rectified once, for the frontend benchmark
};

const Excerpt& LoadExcerpt() {
  static const Excerpt excerpt = [] {
    Excerpt e;
    const fs::path dir = FindEuroc();
    if (dir.empty()) return e;
    const core::EurocDataset dataset(dir);
    e.rig = dataset.calibration();
    const core::StereoRectifier rectifier(e.rig);
    core::StereoFrameReader reader = dataset.ReadStereo();
    core::StereoFrame frame;
    while (reader.Next(&frame)) {
      cv::Mat left, right, left_rect, right_rect;
      core::LoadStereoImages(frame, e.rig, &left, &right);
      rectifier.Rectify(left, right, &left_rect, &right_rect);
      e.t_ns.push_back(frame.t_ns);
      e.left.push_back(left);
      e.right.push_back(right);
      e.left_rect.push_back(left_rect);
      e.right_rect.push_back(right_rect);
    }
    return e;
  }();
  return excerpt;
}

double ThreadCpuMs() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return 1e3 * static_cast<double>(now.tv_sec) + 1e-6 * static_cast<double>(now.tv_nsec);
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

double Percentile90(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[values.size() * 9 / 10];
}

void BM_StereoRectification(benchmark::State& state) {
  const Excerpt& e = LoadExcerpt();
  if (e.t_ns.empty()) {
    state.SkipWithError("EuRoC excerpt not found (set PERCH_EUROC_DIR)");
    return;
  }
  const core::StereoRectifier rectifier(e.rig);
  cv::Mat left_rect, right_rect;
  size_t i = 0;
  for (auto _ : state) {
    rectifier.Rectify(e.left[i], e.right[i], &left_rect, &right_rect);
    benchmark::DoNotOptimize(left_rect.data);
    i = (i + 1) % e.left.size();
  }
}
BENCHMARK(BM_StereoRectification)->Unit(benchmark::kMillisecond);

void BM_VisualFrontendSequence(benchmark::State& state) {
  const Excerpt& e = LoadExcerpt();
  if (e.t_ns.empty()) {
    state.SkipWithError("EuRoC excerpt not found (set PERCH_EUROC_DIR)");
    return;
  }
  std::vector<double> all, keyframe, other, sparse, feature, refine, map_update, pyramid;
  for (auto _ : state) {
    frontend::VisualFrontend visual(frontend::VisualFrontendConfig{}, e.rig);
    frontend::StereoImages images;
    images.rectified = true;
    for (size_t i = 0; i < e.t_ns.size(); ++i) {
      images.left = e.left_rect[i];
      images.right = e.right_rect[i];
      frontend::FrameInput input;
      input.t_ns = e.t_ns[i];
      input.stereo = &images;
      const double start_ms = ThreadCpuMs();
      const frontend::FrameResult result = visual.ProcessFrame(input);
      const double cpu_ms = ThreadCpuMs() - start_ms;
      if (result.status == frontend::TrackingStatus::kLost) state.SkipWithError("tracking lost");
      const frontend::VisualFrameTimings& t = visual.last_timings();
      all.push_back(cpu_ms);
      (result.is_keyframe ? keyframe : other).push_back(cpu_ms);
      if (i == 0) continue;  // the first frame only builds the map
      pyramid.push_back(t.pyramid_ms);
      sparse.push_back(t.sparse_alignment_ms);
      feature.push_back(t.feature_alignment_ms);
      refine.push_back(t.pose_refinement_ms);
      map_update.push_back(t.map_update_ms);
    }
  }
  state.counters["frame_median_ms"] = Median(all);
  state.counters["frame_p90_ms"] = Percentile90(all);
  state.counters["keyframe_median_ms"] = Median(keyframe);
  state.counters["non_keyframe_median_ms"] = Median(other);
  state.counters["wall_pyramid_ms"] = Median(pyramid);
  state.counters["wall_sparse_align_ms"] = Median(sparse);
  state.counters["wall_feature_align_ms"] = Median(feature);
  state.counters["wall_pose_refine_ms"] = Median(refine);
  state.counters["wall_map_update_ms"] = Median(map_update);
  state.counters["keyframes_per_run"] =
      static_cast<double>(keyframe.size()) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_VisualFrontendSequence)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace
}  // namespace perch

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
