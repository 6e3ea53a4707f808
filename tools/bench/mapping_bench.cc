// Mapping and landing speed and accuracy:
//  - BM_DenseStereo: one 752x480 keyframe (a rendered pair at 5 m over the default scene)
//    to a voxelized cloud, per method. Target: <= 15 ms (issue 6).
//  - BM_DenseStereoPipeline: the same pair with the pipelines' mapping defaults
//    (refinement and residual gate included).
//  - BM_Registration: the real LiDAR pair of ../shared/data/icp/kitti_like_scan_pair,
//    own point_to_plane vs PCL LM-ICP (the seed's method) vs PCL GICP on the same clouds
//    and voxel size; counters give the error against relative.txt. Targets: <= 25 ms per
//    pair, >= 20x faster than LM-ICP at equal or better accuracy.
//  - BM_LoopClosureAlignment: a loop closure over rendered flat ground (two keyframes of
//    adjacent survey lines), geometry alone vs with the photometric term; counters give the
//    error against the true relative pose. Target: <= 25 ms per pair.
//  - BM_Fusion: one keyframe cloud into the voxel map and the elevation grid. Target: 5 ms.
//  - BM_SimulatedLanding: a lawnmower flight (99 keyframes over 24 x 18 m) at 4 or 6 m
//    over the default scene, fused with the true poses, evaluated for landing and compared
//    with the simulator's landing truth (precision / recall counters); one iteration.
//  - BM_LandingEvaluation: landing evaluation of a 60 x 60 m grid of 0.1 m cells.

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <system_error>

#include "landing/landing_comparison.h"
#include "landing/landing_map.h"
#include "landing/landing_output.h"
#include "mapping/dense_stereo.h"
#include "mapping/elevation_grid.h"
#include "mapping/mapping_config.h"
#include "mapping/ply_io.h"
#include "mapping/registration.h"
#include "mapping/voxel_map.h"
#include "sim/landing_truth.h"
#include "sim/renderer.h"
#include "tools/map_report.h"

namespace perch {
namespace {

constexpr int kWidth = 752;
constexpr int kHeight = 480;
constexpr double kBaselineM = 0.11;
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
const mapping::RectifiedStereoCamera kCamera{458.0, 458.0, 375.5, 239.5, kBaselineM};

const sim::Scene& DefaultScene() {
  static const sim::Scene scene = sim::BuildScene(sim::SceneConfig(), 1);
  return scene;
}

core::CameraCalibration PinholeCamera() {
  core::CameraCalibration c;
  c.width = kWidth;
  c.height = kHeight;
  c.fx = kCamera.fx;
  c.fy = kCamera.fy;
  c.cx = kCamera.cx;
  c.cy = kCamera.cy;
  return c;
}

// Looking straight down (camera x = world x, camera y = world -y, then turned by yaw_rad
// about the vertical), `altitude_m` above the ground at (x, y).
core::SE3d DownwardPose(double x, double y, double altitude_m, double yaw_rad = 0.0) {
  const Eigen::Matrix3d R_world_cam =
      Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  return core::SE3d(R_world_cam,
                    Eigen::Vector3d(x, y, DefaultScene().terrain.Height(x, y) + altitude_m));
}

struct StereoPair {
  cv::Mat left, right;
};

StereoPair Render(const core::SE3d& T_world_left, int frame) {
  static const sim::Renderer renderer(DefaultScene(), PinholeCamera());
  sim::RenderOptions options;
  options.noise_sigma_gray = 2.0;
  StereoPair pair;
  options.frame_index = 2 * frame;
  renderer.Render(T_world_left, options, &pair.left);
  options.frame_index = 2 * frame + 1;
  const core::SE3d T_left_right(Eigen::Matrix3d::Identity(), Eigen::Vector3d(kBaselineM, 0, 0));
  renderer.Render(T_world_left * T_left_right, options, &pair.right);
  return pair;
}

const StereoPair& KeyframePair() {
  static const StereoPair pair = Render(DownwardPose(6.0, 4.0, 5.0), 0);
  return pair;
}

void BM_DenseStereo(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(2)));
  mapping::DenseStereoConfig config;
  config.method = static_cast<mapping::StereoMethod>(state.range(0));
  config.downsample = static_cast<int>(state.range(1));
  config.num_disparities = static_cast<int>(state.range(3));
  if (config.method == mapping::StereoMethod::kBlockMatching) config.block_size = 11;
  config.pixel_stride = 3 - config.downsample;  // about as many points at both resolutions
  config.Validate();
  const mapping::DenseStereo stereo(config, kCamera);
  const StereoPair& pair = KeyframePair();  // rendered once, outside the timing
  size_t points = 0;
  for (auto _ : state) {
    points = stereo.Compute(pair.left, pair.right).cloud_rect0.size();
  }
  state.counters["points"] = static_cast<double>(points);
  cv::setNumThreads(-1);
}
// The pipelines' dense stereo (mapping::GroundStereoDefaults: block matching at half
// resolution, 21x21 sub-pixel refinement at full resolution, residual gate), one thread.
void BM_DenseStereoPipeline(benchmark::State& state) {
  cv::setNumThreads(1);
  const mapping::DenseStereo stereo(mapping::GroundStereoDefaults(), kCamera);
  const StereoPair& pair = KeyframePair();
  mapping::DenseStereoResult result;
  for (auto _ : state) result = stereo.Compute(pair.left, pair.right);
  state.counters["points"] = static_cast<double>(result.cloud_rect0.size());
  state.counters["gated"] = result.num_points_gated;
  cv::setNumThreads(-1);
}
BENCHMARK(BM_DenseStereoPipeline)->Unit(benchmark::kMillisecond)->UseRealTime();

// Methods: 0 sgbm, 1 sgbm_3way, 2 bm; threads: cv::setNumThreads (1 = one core);
// disparities: 32 at half resolution and 64 at full cover ranges from 0.8 m, 32 at full
// (the pipelines' mapping default) from 1.6 m.
BENCHMARK(BM_DenseStereo)
    ->ArgNames({"method", "downsample", "threads", "disparities"})
    ->Args({static_cast<int>(mapping::StereoMethod::kSgbm3Way), 2, 1, 32})
    ->Args({static_cast<int>(mapping::StereoMethod::kSgbm3Way), 2, 2, 32})
    ->Args({static_cast<int>(mapping::StereoMethod::kSgbm), 2, 1, 32})
    ->Args({static_cast<int>(mapping::StereoMethod::kBlockMatching), 2, 1, 32})
    ->Args({static_cast<int>(mapping::StereoMethod::kSgbm3Way), 1, 1, 64})
    ->Args({static_cast<int>(mapping::StereoMethod::kBlockMatching), 1, 1, 64})
    ->Args({static_cast<int>(mapping::StereoMethod::kBlockMatching), 1, 1, 32})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// $PERCH_SHARED_DATA, else ../shared/data beside an ancestor of the executable.
std::filesystem::path ScanPairDir() {
  const std::filesystem::path relative = std::filesystem::path("icp") / "kitti_like_scan_pair";
  if (const char* shared = std::getenv("PERCH_SHARED_DATA")) return shared / relative;
  std::error_code error;
  std::filesystem::path at = std::filesystem::canonical("/proc/self/exe", error).parent_path();
  for (; !at.empty() && at != at.root_path(); at = at.parent_path()) {
    const std::filesystem::path candidate = at / ".." / "shared" / "data" / relative;
    if (std::filesystem::exists(candidate)) return candidate;
  }
  return relative;
}

void BM_Registration(benchmark::State& state) {
  const std::filesystem::path dir = ScanPairDir();
  if (!std::filesystem::exists(dir / "relative.txt")) {
    state.SkipWithError(("shared data not found: " + dir.string()).c_str());
    return;
  }
  static const mapping::PointCloud target = mapping::ReadPointCloud(dir / "251370668.pcd");
  static const mapping::PointCloud source = mapping::ReadPointCloud(dir / "251371071.pcd");
  Eigen::Matrix4d T;
  std::ifstream in(dir / "relative.txt");
  for (int i = 0; i < 16; ++i) in >> T(i / 4, i % 4);
  const core::SE3d reference = core::SE3d::FromMatrix(T);
  mapping::RegistrationConfig config;
  config.method = static_cast<mapping::RegistrationMethod>(state.range(0));
  config.voxel_size_m = static_cast<double>(state.range(1)) / 100.0;
  config.Validate();
  mapping::RegistrationResult result;
  for (auto _ : state) {
    result = mapping::RegisterClouds(target, source, core::SE3d(), config);
  }
  const core::SE3d error = reference.inverse() * result.T_target_source;
  state.counters["err_cm"] = 100.0 * error.translation().norm();
  state.counters["err_deg"] = Eigen::AngleAxisd(error.quaternion()).angle() / kDegToRad;
  state.counters["iterations"] = result.iterations;
  state.counters["source_points"] = result.num_source_points;
  state.counters["converged"] = result.converged;
}
BENCHMARK(BM_Registration)
    ->ArgNames({"method", "voxel_cm"})
    ->ArgsProduct({{static_cast<int>(mapping::RegistrationMethod::kPointToPlane),
                    static_cast<int>(mapping::RegistrationMethod::kPclNonLinearIcp),
                    static_cast<int>(mapping::RegistrationMethod::kPclGicp)},
                   {10, 25}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// A loop closure over flat textured ground: keyframe pairs rendered 1.5 m apart at 5 m,
// the second turned by 180 deg (the next line of a lawn-mower survey), clouds from the
// pipelines' dense stereo; the second cloud is aligned to the first from a guess 3 cm and
// 0.3 deg off, with the photometric term at intensity_weight_m = weight_um / 1e6 (0 =
// geometry alone). Counters: error against the true relative pose, horizontal and in
// rotation, and the rank.
void BM_LoopClosureAlignment(benchmark::State& state) {
  cv::setNumThreads(1);
  const core::SE3d T_world_c0 = DownwardPose(6.0, 4.0, 5.0);  // KeyframePair()'s
  const core::SE3d T_world_c1 = DownwardPose(7.5, 4.3, 5.0, M_PI);
  const mapping::DenseStereo stereo(mapping::GroundStereoDefaults(), kCamera);
  static const mapping::DenseStereoResult target =
      stereo.Compute(KeyframePair().left, KeyframePair().right);
  static const StereoPair pair1 = Render(T_world_c1, 1);
  static const mapping::DenseStereoResult source = stereo.Compute(pair1.left, pair1.right);
  const core::SE3d truth = T_world_c0.inverse() * T_world_c1;
  const core::SE3d guess =
      truth * core::SE3d(core::ExpSO3(Eigen::Vector3d(0.0, 0.0, 0.3 * kDegToRad)),
                         Eigen::Vector3d(0.02, -0.02, 0.01));
  mapping::RegistrationConfig config;
  config.intensity_weight_m = static_cast<double>(state.range(0)) * 1e-6;
  config.Validate();
  mapping::RegistrationResult result;
  for (auto _ : state) {
    result = mapping::RegisterClouds(target.cloud_rect0, source.cloud_rect0, guess, config,
                                     target.intensity_rect0, source.intensity_rect0);
  }
  const core::SE3d error = truth.inverse() * result.T_target_source;
  state.counters["err_xy_mm"] = 1e3 * error.translation().head<2>().norm();
  state.counters["err_deg"] = Eigen::AngleAxisd(error.quaternion()).angle() / kDegToRad;
  state.counters["rank"] = result.degeneracy.rank;
  state.counters["photometric"] = result.num_photometric;
  cv::setNumThreads(-1);
}
BENCHMARK(BM_LoopClosureAlignment)
    ->ArgName("weight_um")
    ->Arg(0)
    ->Arg(2000)
    ->Arg(12000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_Fusion(benchmark::State& state) {
  mapping::DenseStereoConfig stereo_config;
  stereo_config.Validate();
  const mapping::PointCloud cloud_cam = mapping::DenseStereo(stereo_config, kCamera)
                                            .Compute(KeyframePair().left, KeyframePair().right)
                                            .cloud_rect0;
  mapping::VoxelMapConfig map_config;
  mapping::ElevationGridConfig grid_config;
  mapping::VoxelMap map(map_config);
  mapping::ElevationGrid grid(grid_config);
  const core::SE3d T_world_cam = DownwardPose(6.0, 4.0, 5.0);
  for (auto _ : state) {
    map.Insert(cloud_cam, T_world_cam);
    grid.Insert(cloud_cam, T_world_cam);
  }
  state.counters["points"] = static_cast<double>(cloud_cam.size());
  state.counters["voxels"] = static_cast<double>(map.size());
}
BENCHMARK(BM_Fusion)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SimulatedLanding(benchmark::State& state) {
  const double altitude_m = static_cast<double>(state.range(0));
  mapping::DenseStereoConfig stereo_config;
  stereo_config.Validate();
  const mapping::DenseStereo stereo(stereo_config, kCamera);
  mapping::ElevationGridConfig grid_config;
  grid_config.size_x_m = 24.0;
  grid_config.size_y_m = 18.0;
  landing::LandingConfig landing_config;
  sim::LandingTruthConfig truth_config;  // same footprint and thresholds by default
  const sim::LandingTruth truth = sim::ComputeLandingTruth(DefaultScene(), truth_config);
  const landing::SafetyMask mask = tools::SafetyMaskOf(truth);
  landing::LandingComparison comparison;
  landing::LandingMap map;
  for (auto _ : state) {
    // Keyframe clouds go straight into the grid, so that each cell averages all its points.
    mapping::ElevationGrid grid(grid_config);
    int frame = 0;
    for (double y = -8.0; y <= 8.0; y += 2.0) {
      for (double x = -10.0; x <= 10.0; x += 2.0) {
        const core::SE3d T_world_cam = DownwardPose(x, y, altitude_m);
        const StereoPair pair = Render(T_world_cam, frame++);
        grid.Insert(stereo.Compute(pair.left, pair.right).cloud_rect0, T_world_cam);
      }
    }
    map = landing::EvaluateLanding(grid, landing_config);
    comparison = landing::CompareWithTruth(map, mask);
  }
  state.counters["precision"] = comparison.precision;
  state.counters["recall"] = comparison.recall;
  state.counters["recall_observed"] = comparison.recall_observed;
  state.counters["false_safe"] = static_cast<double>(comparison.false_safe);
  state.counters["coverage"] = comparison.coverage;
  state.counters["sites"] = static_cast<double>(map.sites.size());
  state.counters["unsafe_slope"] = static_cast<double>(map.CountReason(landing::kSlope));
  state.counters["unsafe_roughness"] = static_cast<double>(map.CountReason(landing::kRoughness));
  state.counters["unsafe_step"] = static_cast<double>(map.CountReason(landing::kStep));
  // Set PERCH_BENCH_LANDING_OUT to a folder to look at the result.
  if (const char* dir = std::getenv("PERCH_BENCH_LANDING_OUT")) {
    landing::WriteLandingOutputs(
        map, {}, {}, std::filesystem::path(dir) / ("altitude_" + std::to_string(state.range(0))));
  }
}
BENCHMARK(BM_SimulatedLanding)
    ->ArgName("altitude_m")
    ->Arg(4)
    ->Arg(6)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_LandingEvaluation(benchmark::State& state) {
  mapping::ElevationGridConfig grid_config;
  grid_config.size_x_m = grid_config.size_y_m = 60.0;
  mapping::ElevationGrid grid(grid_config);
  const sim::Heightfield& terrain = DefaultScene().terrain;
  mapping::PointCloud cloud;
  for (double y = -29.9; y < 30.0; y += 0.1) {
    for (double x = -29.9; x < 30.0; x += 0.1) cloud.emplace_back(x, y, terrain.Height(x, y));
  }
  grid.Insert(cloud);
  landing::LandingConfig config;
  for (auto _ : state)
    benchmark::DoNotOptimize(landing::EvaluateLanding(grid, config).sites.size());
  state.counters["cells"] = static_cast<double>(grid.cells().size());
}
BENCHMARK(BM_LandingEvaluation)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace perch

BENCHMARK_MAIN();
