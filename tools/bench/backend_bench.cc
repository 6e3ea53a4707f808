// Backend timings on synthetic visual-inertial flights (tests/backend/synthetic_vio.h):
// - BM_WindowUpdate: one sliding-window update (add a keyframe, solve), window of
//   10 keyframes, without the marginalization that follows;
// - BM_Marginalization: marginalizing the oldest keyframe of that window;
// - BM_BatchSmoothing: a 2,500-keyframe flight over ~25,000 landmarks, sparse Schur.
// Manual time is thread CPU time; the counters give medians over all iterations and the
// problem sizes (means).
// Run: build/bench/backend_bench [--benchmark_filter=...]

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <vector>

#include "backend/batch_smoother.h"
#include "backend/sliding_window_smoother.h"
#include "core/lie.h"
#include "core/time.h"
#include "tests/backend/synthetic_vio.h"
#include "tests/support/synthetic_motion.h"

namespace perch {
namespace {

using backend::BackendConfig;
using backend::FactorSource;
using backend::KeyframeInput;

// A snake-like flight: forward at speed_m_s along x, weaving in y, bobbing in z, yawing.
// Closed-form derivatives give ideal IMU readings (IMU at the body origin).
class SnakeMotion {
 public:
  SnakeMotion(double speed_m_s, double weave_m, double period_s, double height_m)
      : speed_(speed_m_s), weave_(weave_m), w_(2.0 * M_PI / period_s), height_(height_m) {}

  test::MotionState StateAt(double t) const {
    test::MotionState s;
    const double sw = std::sin(w_ * t);
    const double cw = std::cos(w_ * t);
    const double s2 = std::sin(2.0 * w_ * t);
    const double c2 = std::cos(2.0 * w_ * t);
    s.p_world_body = Eigen::Vector3d(speed_ * t, weave_ * sw, height_ + 0.1 * s2);
    s.v_world = Eigen::Vector3d(speed_, weave_ * w_ * cw, 0.2 * w_ * c2);
    s.a_world = Eigen::Vector3d(0.0, -weave_ * w_ * w_ * sw, -0.4 * w_ * w_ * s2);
    const double yaw = 0.3 * sw;
    s.R_world_body = core::ExpSO3Matrix(Eigen::Vector3d(0, 0, yaw));
    s.omega_body = Eigen::Vector3d(0, 0, 0.3 * w_ * cw);
    s.alpha_body = Eigen::Vector3d(0, 0, -0.3 * w_ * w_ * sw);
    return s;
  }

  core::ImuSample ImuAt(int64_t t_ns, const core::SE3d& /*T_body_imu: identity*/,
                        const test::ImuBiases& biases) const {
    const test::MotionState s = StateAt(core::NsToSeconds(t_ns));
    core::ImuSample sample;
    sample.t_ns = t_ns;
    sample.gyro = s.omega_body + biases.gyro;
    sample.accel =
        s.R_world_body.transpose() * (s.a_world - test::SyntheticMotion::GravityWorld()) +
        biases.accel;
    return sample;
  }

 private:
  double speed_;
  double weave_;
  double w_;
  double height_;
};

test::SyntheticVioOptions FlightOptions(double duration_s) {
  test::SyntheticVioOptions options;
  options.duration_s = duration_s;
  options.biases.gyro = Eigen::Vector3d(0.003, -0.002, 0.001);
  options.biases.accel = Eigen::Vector3d(0.04, -0.03, 0.02);
  return options;
}

// 60 s at 1.5 m/s, 1.8 m above the ground: ~110 landmarks in view per keyframe, ~150 in
// the window (tracks split after 10 keyframes, see synthetic_vio.h).
const test::SyntheticVio& WindowFlight() {
  static const test::SyntheticVio flight = [] {
    test::SyntheticVioOptions options = FlightOptions(60.0);
    options.area_min = Eigen::Vector2d(-3.0, -4.0);
    options.area_max = Eigen::Vector2d(93.0, 4.0);
    options.num_landmarks = 12500;
    options.max_track_keyframes = 10;
    return test::MakeSyntheticVio(SnakeMotion(1.5, 1.5, 8.0, 1.8), options);
  }();
  return flight;
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values.empty() ? 0.0 : values[values.size() / 2];
}

// CPU time of this thread: the benchmark machine is shared, and the solver runs on one
// thread (deterministic mode), so wall time would mostly measure the neighbours.
double ThreadSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Runs the window over WindowFlight, restarting at its end. The steps are those of
// SlidingWindowSmoother::AddKeyframe, driven on its KeyframeGraph so that the update and
// the marginalization are timed separately; per iteration the manual time is one of them.
enum class WindowPart { kUpdate, kMarginalization };

void RunWindow(benchmark::State& state, WindowPart part) {
  const test::SyntheticVio& flight = WindowFlight();
  BackendConfig config;
  config.solver.type = static_cast<backend::SolverType>(state.range(0));
  // Second argument: 0 the shipped stopping rule; 1 no early stop, all max_iterations (8)
  // iterations in every update (the workload of the 8 ms target). Two threads
  // (num_threads 2, deterministic false) were measured slower in wall time: 18 ms.
  if (state.range(1) == 1) config.solver.function_tolerance = 1e-15;
  std::unique_ptr<backend::KeyframeGraph> graph;
  size_t next = 0;
  double update_s = 0.0;
  double marginalization_s = 0.0;
  int iterations = 0;
  backend::SolveSummary summary;
  const auto step = [&] {
    const double start = ThreadSeconds();
    graph->AddKeyframe(
        flight.inputs[next],
        next == 0 ? std::optional<backend::KeyframeState>(flight.truth[0]) : std::nullopt);
    ++next;
    const backend::Rejection unhealthy = graph->SolveAndCheck(config.solver, &summary);
    if (unhealthy) state.SkipWithError(unhealthy.message.c_str());
    graph->ReintegrateImu();
    iterations = summary.iterations;
    const double solved = ThreadSeconds();
    if (static_cast<int>(graph->NumKeyframes()) > config.window.size) {
      graph->RemoveOldestKeyframe(true, config.window.first_estimate_jacobians);
    }
    update_s = solved - start;
    marginalization_s = ThreadSeconds() - solved;
  };
  const auto restart = [&] {
    graph = std::make_unique<backend::KeyframeGraph>(config, flight.rig);
    next = 0;
    while (next <= static_cast<size_t>(config.window.size) + 5) step();
  };
  restart();
  std::vector<double> update_ms;
  std::vector<double> marginalization_ms;
  double landmarks = 0.0;
  double visual_factors = 0.0;
  double total_iterations = 0.0;
  // Where the solver's time goes (wall seconds from its summary, summed).
  double jacobian_s = 0.0, residual_s = 0.0, linear_solver_s = 0.0;
  for (auto _ : state) {
    if (next == flight.inputs.size()) {
      state.PauseTiming();
      restart();
      state.ResumeTiming();
    }
    step();
    update_ms.push_back(1e3 * update_s);
    marginalization_ms.push_back(1e3 * marginalization_s);
    state.SetIterationTime(part == WindowPart::kUpdate ? update_s : marginalization_s);
    landmarks += static_cast<double>(graph->NumLandmarkStates());
    visual_factors += graph->graph().NumFactors(FactorSource::kVisual);
    total_iterations += iterations;
    jacobian_s += summary.jacobian_s;
    residual_s += summary.residual_s;
    linear_solver_s += summary.linear_solver_s;
  }
  const double n = static_cast<double>(update_ms.size());
  state.counters["median_update_ms"] = Median(update_ms);
  state.counters["median_marginalization_ms"] = Median(marginalization_ms);
  state.counters["landmarks"] = landmarks / n;
  state.counters["reprojection_factors"] = visual_factors / n;
  state.counters["iterations"] = total_iterations / n;
  state.counters["jacobian_ms"] = 1e3 * jacobian_s / n;
  state.counters["residual_ms"] = 1e3 * residual_s / n;
  state.counters["linear_solver_ms"] = 1e3 * linear_solver_s / n;
}

void BM_WindowUpdate(benchmark::State& state) { RunWindow(state, WindowPart::kUpdate); }
void BM_Marginalization(benchmark::State& state) { RunWindow(state, WindowPart::kMarginalization); }
// Arguments: backend::SolverType (4 = window_schur, the shipped choice; 0 = Ceres'
// dense_schur, 1 = Ceres' sparse_schur) and the stopping rule (above).
BENCHMARK(BM_WindowUpdate)
    ->Args({static_cast<int>(backend::SolverType::kWindowSchur), 0})
    ->Args({static_cast<int>(backend::SolverType::kWindowSchur), 1})
    ->Args({static_cast<int>(backend::SolverType::kDenseSchur), 0})
    ->Args({static_cast<int>(backend::SolverType::kDenseSchur), 1})
    ->Args({static_cast<int>(backend::SolverType::kSparseSchur), 0})
    ->UseManualTime()
    ->Iterations(500)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Marginalization)
    ->Args({static_cast<int>(backend::SolverType::kWindowSchur), 0})
    ->UseManualTime()
    ->Iterations(500)
    ->Unit(benchmark::kMillisecond);

// 250 s at 4 m/s, 2.5 m above ground: 2,501 keyframes over ~25,000 landmarks. The batch
// starts where it would in a run: from the sliding window's estimates of the same flight.
void BM_BatchSmoothing(benchmark::State& state) {
  test::SyntheticVioOptions options = FlightOptions(250.0);
  options.area_min = Eigen::Vector2d(-4.0, -3.3);
  options.area_max = Eigen::Vector2d(1004.0, 3.3);
  options.num_landmarks = 34000;
  options.max_track_keyframes = 10;
  const test::SyntheticVio flight =
      test::MakeSyntheticVio(SnakeMotion(4.0, 1.5, 10.0, 2.5), options);
  BackendConfig config;
  config.batch.solver.type = static_cast<backend::SolverType>(state.range(0));
  std::vector<backend::KeyframeState> window_estimates;
  {
    backend::SlidingWindowSmoother window(config, flight.rig);
    window.SetInitialState(flight.truth.front());
    for (const KeyframeInput& input : flight.inputs) {
      const backend::UpdateReport report = window.AddKeyframe(input);
      if (report.marginalized) window_estimates.push_back(*report.marginalized);
    }
    for (const backend::KeyframeState& s : window.WindowKeyframes()) window_estimates.push_back(s);
  }
  for (auto _ : state) {
    const double build_start = ThreadSeconds();
    backend::BatchSmoother batch(config, flight.rig);
    for (size_t k = 0; k < flight.inputs.size(); ++k) {
      batch.AddKeyframe(flight.inputs[k], window_estimates[k]);
    }
    const double build_s = ThreadSeconds() - build_start;
    const double solve_start = ThreadSeconds();
    const backend::BatchReport report = batch.Optimize();
    state.SetIterationTime(ThreadSeconds() - solve_start);
    std::fprintf(stderr, "%s\n", report.solver_summary.c_str());  // where the time goes
    state.counters["keyframes"] = static_cast<double>(batch.Keyframes().size());
    state.counters["landmarks"] = static_cast<double>(batch.graph().NumLandmarkStates());
    state.counters["reprojection_factors"] = batch.factor_counts()[FactorSource::kVisual];
    state.counters["iterations"] = report.iterations;
    state.counters["build_s"] = build_s;
    state.counters["ok"] = report.ok ? 1 : 0;
    // In mm: Google Benchmark prints 0.0097 as "9.7m" (milli), which reads like metres.
    state.counters["window_rmse_mm"] = 1e3 * test::PositionRmse(window_estimates, flight.truth);
    state.counters["batch_rmse_mm"] = 1e3 * test::PositionRmse(batch.Keyframes(), flight.truth);
  }
}

// Argument: backend::SolverType (1 = sparse_schur, 2 = sparse_normal_cholesky).
BENCHMARK(BM_BatchSmoothing)
    ->Arg(static_cast<int>(backend::SolverType::kSparseSchur))
    ->Arg(static_cast<int>(backend::SolverType::kSparseNormalCholesky))
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace
}  // namespace perch

BENCHMARK_MAIN();
