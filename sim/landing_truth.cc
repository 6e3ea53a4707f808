#include "sim/landing_truth.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <system_error>

#include "core/atomic_file.h"
#include "core/config.h"
#include "core/error.h"
#include "core/image_io.h"

namespace perch::sim {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// The footprint disk as rows of samples: row dy (in [-radius, radius]) spans
// dx in [-half_width[dy + radius], half_width[dy + radius]].
struct Disk {
  int radius = 0;
  std::vector<int> half_width;
  double count = 0.0;
  double sum_xx = 0.0;  // sum of dx^2 (= sum of dy^2) in samples^2
};

Disk MakeDisk(double radius_samples) {
  Disk disk;
  disk.radius = static_cast<int>(std::floor(radius_samples));
  const double r2 = radius_samples * radius_samples;
  for (int dy = -disk.radius; dy <= disk.radius; ++dy) {
    const int w = static_cast<int>(std::floor(std::sqrt(std::max(0.0, r2 - dy * dy))));
    disk.half_width.push_back(w);
    disk.count += 2 * w + 1;
    for (int dx = -w; dx <= w; ++dx) disk.sum_xx += dx * dx;
  }
  return disk;
}

struct CellTruth {
  float slope_deg;
  float roughness_m;
  float step_m;
};

// Plane fit and step height over the disk around sample (sx, sy); see the header.
CellTruth EvaluateCell(const Heightfield& terrain, const Disk& disk, int sx, int sy) {
  const float centre = terrain.At(sx, sy);
  double sum_h = 0.0, sum_xh = 0.0, sum_yh = 0.0, sum_hh = 0.0;
  float step = 0.0f;
  const float* row_above = nullptr;
  int w_above = 0;
  for (int dy = -disk.radius; dy <= disk.radius; ++dy) {
    const int w = disk.half_width[dy + disk.radius];
    const float* row = &terrain.heights()[static_cast<size_t>(sy + dy) * terrain.num_x() + sx];
    double row_h = 0.0, row_xh = 0.0, row_hh = 0.0;
    for (int dx = -w; dx <= w; ++dx) {
      const double h = row[dx] - centre;
      row_h += h;
      row_xh += dx * h;
      row_hh += h * h;
      if (dx > -w) step = std::max(step, std::abs(row[dx] - row[dx - 1]));
    }
    if (row_above != nullptr) {
      const int shared = std::min(w, w_above);
      for (int dx = -shared; dx <= shared; ++dx) {
        step = std::max(step, std::abs(row[dx] - row_above[dx]));
      }
    }
    sum_h += row_h;
    sum_xh += row_xh;
    sum_yh += dy * row_h;
    sum_hh += row_hh;
    row_above = row;
    w_above = w;
  }
  // The disk is symmetric, so the normal equations are diagonal (sum dx = sum dy =
  // sum dx dy = 0). Slopes b, c are per sample; the cell size converts them to m/m.
  const double a = sum_h / disk.count;
  const double b = sum_xh / disk.sum_xx;
  const double c = sum_yh / disk.sum_xx;
  const double residual = std::max(0.0, sum_hh - a * sum_h - b * sum_xh - c * sum_yh);
  const double gradient = std::hypot(b, c) / terrain.cell_size_m();
  return {static_cast<float>(std::atan(gradient) * kRadToDeg),
          static_cast<float>(std::sqrt(residual / disk.count)), step};
}

struct FileNames {
  std::string height = "height.tiff";
  std::string height_mm = "height_mm.png";
  std::string slope_deg = "slope_deg.tiff";
  std::string roughness_m = "roughness_m.tiff";
  std::string step_m = "step_m.tiff";
  std::string safe = "safe.png";
  std::string slope_ok = "slope_ok.png";
  std::string roughness_ok = "roughness_ok.png";
  std::string step_ok = "step_ok.png";

  template <class V>
  void Visit(V& v) {
    v("height", height);
    v("height_mm", height_mm);
    v("slope_deg", slope_deg);
    v("roughness_m", roughness_m);
    v("step_m", step_m);
    v("safe", safe);
    v("slope_ok", slope_ok);
    v("roughness_ok", roughness_ok);
    v("step_ok", step_ok);
  }
  void Validate() const {}
};

// landing_truth.yaml.
struct Header {
  int num_x = 0;
  int num_y = 0;
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
  double footprint_radius_m = 0.0;
  double height_offset_m = 0.0;  // height_mm.png stores (height - offset) in mm
  LandingTruthConfig config;
  FileNames files;

  template <class V>
  void Visit(V& v) {
    v("num_x", num_x);
    v("num_y", num_y);
    v("origin_x_m", origin_x_m);
    v("origin_y_m", origin_y_m);
    v("footprint_radius_m", footprint_radius_m);
    v("height_offset_m", height_offset_m);
    v("config", config);
    v("files", files);
  }
  void Validate() const {
    core::RequireConfig(num_x > 0, "num_x", "must be positive");
    core::RequireConfig(num_y > 0, "num_y", "must be positive");
    core::ValidateSection("config", config);
  }
};

cv::Mat FloatImage(const LandingTruth& truth, const std::vector<float>& values) {
  return cv::Mat(truth.num_y, truth.num_x, CV_32F, const_cast<float*>(values.data())).clone();
}

cv::Mat Mask(const LandingTruth& truth, const std::vector<float>& values, double threshold) {
  cv::Mat mask(truth.num_y, truth.num_x, CV_8U);
  for (size_t i = 0; i < values.size(); ++i) mask.data[i] = values[i] <= threshold ? 255 : 0;
  return mask;
}

cv::Mat ReadImage(const std::filesystem::path& path, int type, const Header& header) {
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) throw core::InputError(path.string() + ": cannot read the image");
  if (image.type() != type || image.rows != header.num_y || image.cols != header.num_x) {
    throw core::InputError(path.string() + ": expected a " + std::to_string(header.num_x) + "x" +
                           std::to_string(header.num_y) + " image of type " + std::to_string(type) +
                           ", got " + std::to_string(image.cols) + "x" +
                           std::to_string(image.rows) + " of type " + std::to_string(image.type()));
  }
  return image;
}

std::vector<float> FloatValues(const cv::Mat& image) {
  const cv::Mat continuous = image.isContinuous() ? image : image.clone();
  return std::vector<float>(continuous.ptr<float>(), continuous.ptr<float>() + continuous.total());
}

}  // namespace

LandingTruth ComputeLandingTruth(const Scene& scene, const LandingTruthConfig& config) {
  const Heightfield& terrain = scene.terrain;
  const int stride =
      std::max(1, static_cast<int>(std::lround(config.cell_size_m / terrain.cell_size_m())));
  const Disk disk = MakeDisk(config.footprint_radius_m() / terrain.cell_size_m());
  LandingTruth truth;
  truth.config = config;
  truth.config.cell_size_m = stride * terrain.cell_size_m();
  if (terrain.num_x() - 1 < 2 * disk.radius || terrain.num_y() - 1 < 2 * disk.radius) {
    throw core::DegenerateInputError("landing truth: a footprint of radius " +
                                     std::to_string(config.footprint_radius_m()) +
                                     " m does not fit into the terrain");
  }
  truth.num_x = (terrain.num_x() - 1 - 2 * disk.radius) / stride + 1;
  truth.num_y = (terrain.num_y() - 1 - 2 * disk.radius) / stride + 1;
  truth.origin_x_m = terrain.X(disk.radius);
  truth.origin_y_m = terrain.Y(disk.radius);
  const size_t num_cells = static_cast<size_t>(truth.num_x) * truth.num_y;
  truth.height_m.resize(num_cells);
  truth.slope_deg.resize(num_cells);
  truth.roughness_m.resize(num_cells);
  truth.step_m.resize(num_cells);
  truth.safe.resize(num_cells);
  cv::parallel_for_(cv::Range(0, truth.num_y), [&](const cv::Range& rows) {
    for (int iy = rows.start; iy < rows.end; ++iy) {
      for (int ix = 0; ix < truth.num_x; ++ix) {
        const int sx = disk.radius + ix * stride;
        const int sy = disk.radius + iy * stride;
        const CellTruth cell = EvaluateCell(terrain, disk, sx, sy);
        const size_t k = truth.Index(ix, iy);
        truth.height_m[k] = terrain.At(sx, sy);
        truth.slope_deg[k] = cell.slope_deg;
        truth.roughness_m[k] = cell.roughness_m;
        truth.step_m[k] = cell.step_m;
        truth.safe[k] = cell.slope_deg <= config.max_slope_deg &&
                        cell.roughness_m <= config.max_roughness_m &&
                        cell.step_m <= config.max_step_m;
      }
    }
  });
  return truth;
}

void WriteLandingTruth(const LandingTruth& truth, const std::filesystem::path& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error)
    throw core::OutputError(dir.string() + ": cannot create the folder: " + error.message());
  Header header;
  header.num_x = truth.num_x;
  header.num_y = truth.num_y;
  header.origin_x_m = truth.origin_x_m;
  header.origin_y_m = truth.origin_y_m;
  header.footprint_radius_m = truth.config.footprint_radius_m();
  header.config = truth.config;
  const auto [lo, hi] = std::minmax_element(truth.height_m.begin(), truth.height_m.end());
  header.height_offset_m = truth.height_m.empty() ? 0.0 : std::floor(*lo * 1000.0) / 1000.0;
  if (!truth.height_m.empty() && *hi - header.height_offset_m > 65.535) {
    throw core::OutputError(dir.string() + ": height range exceeds the 65.535 m of height_mm.png");
  }
  const FileNames& files = header.files;
  const LandingTruthConfig& c = truth.config;
  core::WriteImageAtomic(dir / files.height, FloatImage(truth, truth.height_m));
  core::WriteImageAtomic(dir / files.slope_deg, FloatImage(truth, truth.slope_deg));
  core::WriteImageAtomic(dir / files.roughness_m, FloatImage(truth, truth.roughness_m));
  core::WriteImageAtomic(dir / files.step_m, FloatImage(truth, truth.step_m));
  cv::Mat height_mm(truth.num_y, truth.num_x, CV_16U);
  for (size_t i = 0; i < truth.height_m.size(); ++i) {
    height_mm.ptr<uint16_t>()[i] =
        static_cast<uint16_t>(std::lround((truth.height_m[i] - header.height_offset_m) * 1000.0));
  }
  core::WriteImageAtomic(dir / files.height_mm, height_mm);
  cv::Mat safe(truth.num_y, truth.num_x, CV_8U);
  for (size_t i = 0; i < truth.safe.size(); ++i) safe.data[i] = truth.safe[i] ? 255 : 0;
  core::WriteImageAtomic(dir / files.safe, safe);
  core::WriteImageAtomic(dir / files.slope_ok, Mask(truth, truth.slope_deg, c.max_slope_deg));
  core::WriteImageAtomic(dir / files.roughness_ok,
                         Mask(truth, truth.roughness_m, c.max_roughness_m));
  core::WriteImageAtomic(dir / files.step_ok, Mask(truth, truth.step_m, c.max_step_m));
  core::WriteFileAtomic(dir / "landing_truth.yaml",
                        "# Ground-truth landing map (perch sim/landing_truth.h). Cell (ix, iy) "
                        "is image column ix, row iy,\n# centred at origin + (ix, iy) * "
                        "config.cell_size_m.\n" +
                            core::ConfigToYaml(header));
}

LandingTruth ReadLandingTruth(const std::filesystem::path& dir) {
  const Header header = core::LoadConfigFile<Header>(dir / "landing_truth.yaml");
  LandingTruth truth;
  truth.config = header.config;
  truth.num_x = header.num_x;
  truth.num_y = header.num_y;
  truth.origin_x_m = header.origin_x_m;
  truth.origin_y_m = header.origin_y_m;
  truth.height_m = FloatValues(ReadImage(dir / header.files.height, CV_32F, header));
  truth.slope_deg = FloatValues(ReadImage(dir / header.files.slope_deg, CV_32F, header));
  truth.roughness_m = FloatValues(ReadImage(dir / header.files.roughness_m, CV_32F, header));
  truth.step_m = FloatValues(ReadImage(dir / header.files.step_m, CV_32F, header));
  const cv::Mat safe = ReadImage(dir / header.files.safe, CV_8U, header);
  truth.safe.resize(truth.height_m.size());
  for (size_t i = 0; i < truth.safe.size(); ++i) truth.safe[i] = safe.data[i] != 0 ? 1 : 0;
  return truth;
}

}  // namespace perch::sim
