#include "core/sensor_yaml.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::core {
namespace {

// EuRoC V1_01 cam0 in the original layout (one key per line, so cases can swap lines).
const char* const kCameraYaml = R"(%YAML:1.0
sensor_type: camera
T_BS:
  cols: 4
  rows: 4
  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,
        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
         0.0, 0.0, 0.0, 1.0]
rate_hz: 20
resolution: [752, 480]
camera_model: pinhole
intrinsics: [458.654, 457.296, 367.215, 248.375] #fu, fv, cu, cv
distortion_model: radial-tangential
distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
)";

const char* const kImuYaml = R"(%YAML:1.0
#Default imu sensor yaml file
sensor_type: imu
comment: VI-Sensor IMU (ADIS16448)
T_BS:
  cols: 4
  rows: 4
  data: [1.0, 0.0, 0.0, 0.0,
         0.0, 1.0, 0.0, 0.0,
         0.0, 0.0, 1.0, 0.0,
         0.0, 0.0, 0.0, 1.0]
rate_hz: 200
gyroscope_noise_density: 1.6968e-04     # [ rad / s / sqrt(Hz) ]
gyroscope_random_walk: 1.9393e-05       # [ rad / s^2 / sqrt(Hz) ]
accelerometer_noise_density: 2.0000e-3  # [ m / s^2 / sqrt(Hz) ]
accelerometer_random_walk: 3.0000e-3    # [ m / s^3 / sqrt(Hz) ]
)";

// `text` with its 1-based line `line` replaced (an empty replacement keeps the numbering).
std::string ReplaceLine(const std::string& text, int line, const std::string& replacement) {
  std::istringstream in(text);
  std::string out, current;
  for (int n = 1; std::getline(in, current); ++n) out += (n == line ? replacement : current) + "\n";
  return out;
}

std::filesystem::path WriteText(const std::string& name, const std::string& text) {
  const std::filesystem::path path = test::MakeTempDir() / name;
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(void (*read)(const std::filesystem::path&), const std::filesystem::path& path) {
  try {
    read(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

void ReadCamera(const std::filesystem::path& path) { ReadCameraYaml(path, "cam0"); }
void ReadImu(const std::filesystem::path& path) { ReadImuYaml(path); }

TEST(SensorYamlTest, ReadsEurocCamera) {
  const CameraCalibration camera = ReadCameraYaml(WriteText("cam0.yaml", kCameraYaml), "cam0");
  EXPECT_EQ(camera.name, "cam0");
  EXPECT_EQ(camera.width, 752);
  EXPECT_EQ(camera.height, 480);
  EXPECT_EQ(camera.rate_hz, 20.0);
  EXPECT_EQ(camera.fx, 458.654);
  EXPECT_EQ(camera.fy, 457.296);
  EXPECT_EQ(camera.cx, 367.215);
  EXPECT_EQ(camera.cy, 248.375);
  EXPECT_EQ(camera.distortion_model, DistortionModel::kRadialTangential);
  EXPECT_EQ(camera.distortion,
            (std::vector<double>{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}));
  Eigen::Matrix4d T_expected;
  T_expected << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
      0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768, -0.0257744366974,
      0.00375618835797, 0.999660727178, 0.00981073058949, 0.0, 0.0, 0.0, 1.0;
  // The rotation is projected onto SO(3); EuRoC's is orthonormal to about 1e-10.
  EXPECT_LT((camera.T_body_cam.matrix() - T_expected).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(camera.T_body_cam.translation(), Eigen::Vector3d(T_expected.topRightCorner<3, 1>()));
}

TEST(SensorYamlTest, ReadsEurocImu) {
  const ImuCalibration imu = ReadImuYaml(WriteText("imu0.yaml", kImuYaml));
  EXPECT_EQ(imu.rate_hz, 200.0);
  EXPECT_EQ(imu.gyro_noise_density, 1.6968e-04);
  EXPECT_EQ(imu.gyro_random_walk, 1.9393e-05);
  EXPECT_EQ(imu.accel_noise_density, 2.0e-3);
  EXPECT_EQ(imu.accel_random_walk, 3.0e-3);
  EXPECT_TRUE(imu.T_body_imu.matrix().isIdentity(0.0));
}

TEST(SensorYamlTest, AcceptsDistortionModelAliases) {
  const std::vector<std::pair<std::string, DistortionModel>> aliases = {
      {"radtan", DistortionModel::kRadialTangential},
      {"equidistant", DistortionModel::kEquidistant},
      {"equi", DistortionModel::kEquidistant},
      {"fisheye", DistortionModel::kEquidistant}};
  const std::filesystem::path dir = test::MakeTempDir();
  for (const auto& [name, model] : aliases) {
    const std::filesystem::path path = dir / (name + ".yaml");
    std::ofstream(path) << ReplaceLine(kCameraYaml, 14, "distortion_model: " + name);
    const CameraCalibration camera = ReadCameraYaml(path, "cam0");
    EXPECT_EQ(camera.distortion_model, model) << name;
    EXPECT_EQ(camera.distortion.size(), 4u) << name;
  }
}

TEST(SensorYamlTest, NoneNeedsNoCoefficients) {
  const std::string text =
      ReplaceLine(ReplaceLine(kCameraYaml, 14, "distortion_model: none"), 15, "");
  const CameraCalibration camera = ReadCameraYaml(WriteText("cam0.yaml", text), "cam0");
  EXPECT_EQ(camera.distortion_model, DistortionModel::kNone);
  EXPECT_TRUE(camera.distortion.empty());
}

struct ErrorCase {
  const char* name;
  int line;                 // line of kCameraYaml to replace
  int through;              // lines (line, through] are emptied
  const char* replacement;  // new text of `line`
  const char* expected;     // message after "path:"
};

class CameraYamlErrorTest : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(CameraYamlErrorTest, GivesExactMessage) {
  const ErrorCase& c = GetParam();
  std::string text = ReplaceLine(kCameraYaml, c.line, c.replacement);
  for (int line = c.line + 1; line <= c.through; ++line) text = ReplaceLine(text, line, "");
  const std::filesystem::path path = WriteText("sensor.yaml", text);
  EXPECT_EQ(ErrorOf(ReadCamera, path), path.string() + ":" + c.expected);
}

const ErrorCase kCameraErrors[] = {
    {"MissingKey", 10, 0, "", "2:1: rate_hz: missing key"},
    {"NullValue", 10, 0, "rate_hz:", "2:1: rate_hz: missing key"},
    {"NotANumber", 10, 0, "rate_hz: fast", "10:10: rate_hz: expected a number, got 'fast'"},
    {"NotFinite", 10, 0, "rate_hz: .inf", "10:10: rate_hz: expected a finite number, got '.inf'"},
    {"NotPositive", 10, 0, "rate_hz: -20", "10:10: rate_hz: expected a positive number, got '-20'"},
    {"SequenceForNumber", 10, 0, "rate_hz: [20]",
     "10:10: rate_hz: expected a number, got a sequence"},
    {"ResolutionSize", 11, 0, "resolution: [752]",
     "11:13: resolution: expected a sequence of 2 values, got 1"},
    {"ResolutionNotSequence", 11, 0, "resolution: 752",
     "11:13: resolution: expected a sequence of 2 values, got '752'"},
    {"ResolutionNotInteger", 11, 0, "resolution: [752, 480.5]",
     "11:19: resolution: expected a positive integer, got '480.5'"},
    {"ResolutionZero", 11, 0, "resolution: [0, 480]",
     "11:14: resolution: expected a positive integer, got '0'"},
    {"CameraModel", 12, 0, "camera_model: omni",
     "12:15: camera_model: unsupported camera model 'omni' (expected pinhole)"},
    {"IntrinsicsSize", 13, 0, "intrinsics: [458.654, 457.296, 367.215]",
     "13:13: intrinsics: expected a sequence of 4 values, got 3"},
    {"IntrinsicsNotNumber", 13, 0, "intrinsics: [458.654, x, 367.215, 248.375]",
     "13:23: intrinsics: expected a number, got 'x'"},
    {"FocalLengthNotPositive", 13, 0, "intrinsics: [458.654, -1, 367.215, 248.375]",
     "13:23: intrinsics: expected positive focal lengths fu, fv, got -1"},
    {"DistortionModel", 14, 0, "distortion_model: kannala-brandt8",
     "14:19: distortion_model: unsupported distortion model 'kannala-brandt8' (expected "
     "radial-tangential, radtan, equidistant, equi, fisheye or none)"},
    {"DistortionSize", 15, 0, "distortion_coefficients: [-0.28, 0.07, 0.0001, 0.0, 0.1]",
     "15:26: distortion_coefficients: expected a sequence of 4 values, got 5"},
    {"DistortionMissing", 15, 0, "", "2:1: distortion_coefficients: missing key"},
    {"SensorType", 2, 0, "sensor_type: imu", "2:14: sensor_type: expected camera, got 'imu'"},
    {"TransformRows", 5, 0, "  rows: 3", "5:9: T_BS.rows: expected 4, got '3'"},
    {"TransformNotMap", 3, 9, "T_BS: [1, 0]",
     "3:7: T_BS: expected a map with rows, cols and data, got a sequence"},
    {"TransformDataMissing", 6, 9, "", "4:3: T_BS.data: missing key"},
    {"TransformLastRow", 9, 0, "         0.0, 0.0, 0.0, 2.0]",
     "6:9: T_BS.data: last row must be [0, 0, 0, 1]"},
    {"TransformNotRigid", 6, 9, "  data: [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1]",
     "6:9: T_BS.data: not a rigid transform (|R^T R - I| = 3, det R = 8; "
     "expected at most 1e-06 and det R > 0)"},
    {"YamlSyntax", 13, 0, "intrinsics: [458.654, 457.296",
     "14:17: invalid YAML: end of sequence flow not found"},
};

INSTANTIATE_TEST_SUITE_P(SensorYamlTest, CameraYamlErrorTest, ::testing::ValuesIn(kCameraErrors),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(SensorYamlTest, ReflectionIsNotRigid) {
  std::string text = ReplaceLine(kCameraYaml, 6, "  data: [1.0, 0.0, 0.0, 0.0,");
  text = ReplaceLine(text, 7, "         0.0, 1.0, 0.0, 0.0,");
  text = ReplaceLine(text, 8, "         0.0, 0.0, -1.0, 0.0,");
  const std::filesystem::path path = WriteText("sensor.yaml", text);
  EXPECT_EQ(ErrorOf(ReadCamera, path),
            path.string() +
                ":6:9: T_BS.data: not a rigid transform (|R^T R - I| = 0, det R = -1; expected "
                "at most 1e-06 and det R > 0)");
}

TEST(SensorYamlTest, NoneWithNonZeroCoefficientsIsAnError) {
  const std::filesystem::path path =
      WriteText("sensor.yaml", ReplaceLine(kCameraYaml, 14, "distortion_model: none"));
  EXPECT_EQ(ErrorOf(ReadCamera, path),
            path.string() +
                ":15:26: distortion_coefficients: expected zeros for distortion_model none, got "
                "[-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]");
}

TEST(SensorYamlTest, ImuErrorsNameTheKey) {
  const std::filesystem::path dir = test::MakeTempDir();
  const std::filesystem::path zero = dir / "zero.yaml";
  std::ofstream(zero) << ReplaceLine(kImuYaml, 14, "gyroscope_random_walk: 0");
  EXPECT_EQ(ErrorOf(ReadImu, zero),
            zero.string() + ":14:24: gyroscope_random_walk: expected a positive number, got '0'");
  const std::filesystem::path missing = dir / "missing.yaml";
  std::ofstream(missing) << ReplaceLine(kImuYaml, 16, "");
  EXPECT_EQ(ErrorOf(ReadImu, missing),
            missing.string() + ":3:1: accelerometer_random_walk: missing key");
  const std::filesystem::path camera = dir / "camera.yaml";
  std::ofstream(camera) << kCameraYaml;
  EXPECT_EQ(ErrorOf(ReadImu, camera),
            camera.string() + ":2:14: sensor_type: expected imu, got 'camera'");
}

TEST(SensorYamlTest, FileErrors) {
  const std::filesystem::path dir = test::MakeTempDir();
  EXPECT_EQ(ErrorOf(ReadCamera, dir / "absent.yaml"),
            "cannot open " + (dir / "absent.yaml").string() + ": No such file or directory");
  const std::filesystem::path list = dir / "list.yaml";
  std::ofstream(list) << "%YAML:1.0\n- 1\n- 2\n";
  EXPECT_EQ(ErrorOf(ReadCamera, list),
            list.string() + ": expected a map of sensor keys, got a sequence");
}

void ExpectSameTransform(const SE3d& a, const SE3d& b) {
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(SensorYamlTest, CameraRoundTrip) {
  const std::filesystem::path dir = test::MakeTempDir();
  CameraCalibration camera;
  camera.name = "cam1";
  camera.width = 640;
  camera.height = 400;
  camera.rate_hz = 30.000000001;
  camera.fx = 0.1 + 0.2;  // not representable in short decimal form
  camera.fy = 381.25;
  camera.cx = 319.5;
  camera.cy = -1.0 / 3.0;
  camera.T_body_cam =
      SE3d(Eigen::Quaterniond(0.3, -0.5, 0.7, 0.1), Eigen::Vector3d(0.11, -1e-17, 2.5));
  for (const DistortionModel model : {DistortionModel::kRadialTangential,
                                      DistortionModel::kEquidistant, DistortionModel::kNone}) {
    camera.distortion_model = model;
    camera.distortion = model == DistortionModel::kNone
                            ? std::vector<double>{}
                            : std::vector<double>{-0.2834, 7.4e-2, 1.0 / 7.0, -0.0};
    const std::filesystem::path path = dir / "sensor.yaml";
    WriteCameraYaml(path, camera);
    std::ifstream in(path);
    std::string first_line;
    std::getline(in, first_line);
    EXPECT_EQ(first_line, "%YAML:1.0");

    const CameraCalibration read = ReadCameraYaml(path, "cam1");
    EXPECT_EQ(read.name, camera.name);
    EXPECT_EQ(read.width, camera.width);
    EXPECT_EQ(read.height, camera.height);
    EXPECT_EQ(read.rate_hz, camera.rate_hz);
    EXPECT_EQ(read.fx, camera.fx);
    EXPECT_EQ(read.fy, camera.fy);
    EXPECT_EQ(read.cx, camera.cx);
    EXPECT_EQ(read.cy, camera.cy);
    EXPECT_EQ(read.distortion_model, camera.distortion_model);
    EXPECT_EQ(read.distortion, camera.distortion);
    EXPECT_EQ(read.T_body_cam.translation(), camera.T_body_cam.translation());
    ExpectSameTransform(read.T_body_cam, camera.T_body_cam);
  }
}

TEST(SensorYamlTest, ImuRoundTrip) {
  ImuCalibration imu;
  imu.rate_hz = 400.0;
  imu.gyro_noise_density = 1.6968e-04;
  imu.gyro_random_walk = 1.9393e-05 / 3.0;
  imu.accel_noise_density = 2.0e-3;
  imu.accel_random_walk = 3.0e-3;
  imu.T_body_imu =
      SE3d(Eigen::Quaterniond(0.9, 0.1, -0.2, 0.3), Eigen::Vector3d(0.01, 0.02, -0.03));
  const std::filesystem::path path = test::MakeTempDir() / "sensor.yaml";
  WriteImuYaml(path, imu);
  const ImuCalibration read = ReadImuYaml(path);
  EXPECT_EQ(read.rate_hz, imu.rate_hz);
  EXPECT_EQ(read.gyro_noise_density, imu.gyro_noise_density);
  EXPECT_EQ(read.gyro_random_walk, imu.gyro_random_walk);
  EXPECT_EQ(read.accel_noise_density, imu.accel_noise_density);
  EXPECT_EQ(read.accel_random_walk, imu.accel_random_walk);
  EXPECT_EQ(read.T_body_imu.translation(), imu.T_body_imu.translation());
  ExpectSameTransform(read.T_body_imu, imu.T_body_imu);
}

TEST(SensorYamlTest, WriterLeavesNoTemporaryFile) {
  const std::filesystem::path dir = test::MakeTempDir();
  std::ofstream(dir / "imu0.yaml") << kImuYaml;
  WriteImuYaml(dir / "sensor.yaml", ReadImuYaml(dir / "imu0.yaml"));
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"imu0.yaml", "sensor.yaml"}));
}

}  // namespace
}  // namespace perch::core
