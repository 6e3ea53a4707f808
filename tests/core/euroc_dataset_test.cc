#include "core/euroc_dataset.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/stereo_image_loader.h"
#include "tests/support/test_data.h"
#include "tests/support/tiny_dataset.h"

namespace perch::core {
namespace {

constexpr int64_t kT0 = 1'403'715'273'262'142'976;
constexpr int64_t kPeriod = 50'000'000;  // 20 Hz

std::vector<int64_t> Stamps(int count) {
  std::vector<int64_t> stamps;
  for (int i = 0; i < count; ++i) stamps.push_back(kT0 + i * kPeriod);
  return stamps;
}

// A tiny EuRoC dataset in a fresh temp folder: 8x6 cameras, an IMU, optional ground truth.
class SyntheticDataset {
 public:
  SyntheticDataset() : root_(test::MakeTempDir()), mav0_(root_ / "mav0") {
    test::WriteTinyCalibration(mav0_);
    std::string rows = "#timestamp [ns],wx,wy,wz,ax,ay,az\n";
    for (int i = 0; i < 5; ++i) rows += std::to_string(kT0 + i * 5'000'000) + ",0,0,0,0,0,9.81\n";
    Write(mav0_ / "imu0" / "data.csv", rows);
  }

  const std::filesystem::path& root() const { return root_; }
  const std::filesystem::path& mav0() const { return mav0_; }
  std::filesystem::path Csv(const std::string& cam) const { return mav0_ / cam / "data.csv"; }

  void Image(const std::string& cam, const std::string& name, int width = 8, int height = 6) const {
    cv::imwrite((mav0_ / cam / "data" / name).string(),
                cv::Mat(height, width, CV_8UC1, cv::Scalar(7)));
  }

  // Writes an image per stamp and the table; `extra_rows` are appended verbatim.
  void Frames(const std::string& cam, const std::vector<int64_t>& stamps,
              const std::string& extra_rows = "") const {
    std::string rows = "#timestamp [ns],filename\n";
    for (int64_t t : stamps) {
      Image(cam, std::to_string(t) + ".png");
      rows += std::to_string(t) + "," + std::to_string(t) + ".png\n";
    }
    Write(Csv(cam), rows + extra_rows);
  }

  static void Write(const std::filesystem::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
  }

 private:
  std::filesystem::path root_;
  std::filesystem::path mav0_;
};

std::vector<StereoFrame> ReadAll(StereoFrameReader* reader) {
  std::vector<StereoFrame> frames;
  StereoFrame frame;
  while (reader->Next(&frame)) frames.push_back(frame);
  return frames;
}

TEST(EurocDatasetTest, PairsByTimestampWithinTolerance) {
  const SyntheticDataset data;
  const std::vector<int64_t> left = Stamps(6);
  // Jitter up to the 2 ms tolerance (inclusive), both signs.
  const std::vector<int64_t> jitter = {0, 1'500'000, -1'999'999, 2'000'000, -2'000'000, 7};
  std::vector<int64_t> right;
  for (size_t i = 0; i < left.size(); ++i) right.push_back(left[i] + jitter[i]);
  data.Frames("cam0", left);
  data.Frames("cam1", right);

  const EurocDataset dataset(data.root());
  StereoFrameReader reader = dataset.ReadStereo();
  const std::vector<StereoFrame> frames = ReadAll(&reader);
  ASSERT_EQ(frames.size(), left.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].t_ns, left[i]);
    EXPECT_EQ(frames[i].t_right_ns, right[i]);
    EXPECT_EQ(frames[i].left_path,
              data.mav0() / "cam0" / "data" / (std::to_string(left[i]) + ".png"));
    EXPECT_EQ(frames[i].right_path,
              data.mav0() / "cam1" / "data" / (std::to_string(right[i]) + ".png"));
  }
  EXPECT_EQ(reader.unpaired_left(), 0u);
  EXPECT_EQ(reader.unpaired_right(), 0u);
  EXPECT_EQ(reader.pair_rejects().accepted(), 6u);
  EXPECT_EQ(reader.pair_rejects().rejected(), 0u);
}

TEST(EurocDatasetTest, CountsUnpairedFramesInsteadOfPairingByIndex) {
  const SyntheticDataset data;
  const std::vector<int64_t> t = Stamps(6);
  // cam1 misses frame 1, has frame 3 3 ms late, and has one frame before and two after cam0.
  data.Frames("cam0", {t[0], t[1], t[2], t[3], t[4]});
  data.Frames("cam1", {t[0] - kPeriod, t[0], t[2], t[3] + 3'000'000, t[4], t[5], t[5] + kPeriod});

  EurocReadOptions options;
  options.max_rejected_fraction = 1.0;
  const EurocDataset dataset(data.root(), options);
  StereoFrameReader reader = dataset.ReadStereo();
  const std::vector<StereoFrame> frames = ReadAll(&reader);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].t_right_ns, t[0]);
  EXPECT_EQ(frames[1].t_right_ns, t[2]);
  EXPECT_EQ(frames[2].t_right_ns, t[4]);
  EXPECT_EQ(reader.unpaired_left(), 2u);
  EXPECT_EQ(reader.unpaired_right(), 4u);
  EXPECT_EQ(reader.pair_rejects().count(RejectKind::kUnpaired), 6u);
  const std::string left_csv = data.Csv("cam0").string();
  const std::string right_csv = data.Csv("cam1").string();
  EXPECT_EQ(reader.pair_rejects().messages(),
            (std::vector<std::string>{
                right_csv + ":2: unpaired cam1 frame " + std::to_string(t[0] - kPeriod) +
                    " (expected a cam0 frame within 2 ms, got next cam0 frame 50 ms later)",
                left_csv + ":3: unpaired cam0 frame " + std::to_string(t[1]) +
                    " (expected a cam1 frame within 2 ms, got next cam1 frame 50 ms later)",
                left_csv + ":5: unpaired cam0 frame " + std::to_string(t[3]) +
                    " (expected a cam1 frame within 2 ms, got next cam1 frame 3 ms later)",
                right_csv + ":5: unpaired cam1 frame " + std::to_string(t[3] + 3'000'000) +
                    " (expected a cam0 frame within 2 ms, got next cam0 frame 47 ms later)",
                right_csv + ":7: unpaired cam1 frame " + std::to_string(t[5]) +
                    " (expected a cam0 frame within 2 ms, got no further cam0 frames)",
                right_csv + ":8: unpaired cam1 frame " + std::to_string(t[5] + kPeriod) +
                    " (expected a cam0 frame within 2 ms, got no further cam0 frames)"}));

  // A wider tolerance pairs the late frame.
  options.stereo_pair_tolerance_ns = 3'000'000;
  const EurocDataset wide(data.root(), options);
  StereoFrameReader wide_reader = wide.ReadStereo();
  EXPECT_EQ(ReadAll(&wide_reader).size(), 4u);
}

TEST(EurocDatasetTest, RejectsEachBadRowKindWithExactMessage) {
  const SyntheticDataset data;
  const std::vector<int64_t> t = Stamps(10);
  data.Image("cam1", "escape.png");
  const std::string absolute = (data.mav0() / "cam1" / "data" / "escape.png").string();
  const std::string ts = std::to_string(t[1]);
  data.Frames("cam0", {t[0], t[1]},
              std::to_string(t[2]) + "," + ts + ".png,extra\n" +            // line 4
                  "14037x5273," + ts + ".png\n" +                           // line 5
                  std::to_string(t[0]) + "," + ts + ".png\n" +              // line 6
                  ts + "," + ts + ".png\n" +                                // line 7
                  std::to_string(t[3]) + ",absent.png\n" +                  // line 8
                  std::to_string(t[4]) + ",../../cam1/data/escape.png\n" +  // line 9
                  std::to_string(t[5]) + "," + absolute + "\n" +            // line 10
                  std::to_string(t[6]) + ",sub/../../x.png\n" +             // line 11
                  std::to_string(t[7]) + ",\n");                            // line 12
  data.Frames("cam1", {t[0], t[1]});

  EurocReadOptions options;
  options.max_rejected_fraction = 1.0;
  const EurocDataset dataset(data.root(), options);
  const EurocSummary summary = dataset.Summarize();
  const RowRejects& rejects = summary.cam0_rejects;
  const std::string csv = data.Csv("cam0").string();
  const std::string data_dir = (data.mav0() / "cam0" / "data").string();
  EXPECT_EQ(rejects.messages(),
            (std::vector<std::string>{
                csv + ":4: wrong column count (expected 2 columns, got 3)",
                csv + ":5: bad timestamp in column 1 (expected an integer in ns, got '14037x5273')",
                csv + ":6: non-increasing timestamp (expected > " + ts + " of line 3, got " +
                    std::to_string(t[0]) + ")",
                csv + ":7: duplicate timestamp (expected > " + ts + " of line 3, got " + ts + ")",
                csv + ":8: missing image file (expected an existing file, got '" + data_dir +
                    "/absent.png')",
                csv + ":9: image path leaves the data folder (expected a path inside " + data_dir +
                    ", got '../../cam1/data/escape.png')",
                csv + ":10: absolute image path (expected a path relative to " + data_dir +
                    ", got '" + absolute + "')",
                csv + ":11: image path leaves the data folder (expected a path inside " + data_dir +
                    ", got 'sub/../../x.png')",
                csv + ":12: empty image file name (expected a file name, got '')"}));
  EXPECT_EQ(rejects.accepted(), 2u);
  EXPECT_EQ(rejects.count(RejectKind::kColumnCount), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kBadNumber), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kNonIncreasingTime), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kDuplicateTime), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kMissingFile), 2u);
  EXPECT_EQ(rejects.count(RejectKind::kPathOutsideDataset), 3u);
  EXPECT_EQ(summary.cam0.count(), 2u);
  // Rejected rows never reach the pairing.
  EXPECT_EQ(summary.stereo.count(), 2u);
  EXPECT_EQ(summary.unpaired_left, 0u);
}

TEST(EurocDatasetTest, MissingImagesAreAcceptedWhenNotChecked) {
  const SyntheticDataset data;
  data.Frames("cam0", Stamps(2), std::to_string(kT0 + 2 * kPeriod) + ",absent.png\n");
  data.Frames("cam1", Stamps(3));
  EurocReadOptions options;
  options.check_image_files = false;
  const EurocSummary summary = EurocDataset(data.root(), options).Summarize();
  EXPECT_EQ(summary.cam0.count(), 3u);
  EXPECT_EQ(summary.stereo.count(), 3u);
  EXPECT_NO_THROW(summary.Enforce(options));
}

// 99 good rows and `bad` rows with a missing image in cam0.
EurocSummary SummaryWithBadRows(const SyntheticDataset& data, int bad,
                                const EurocReadOptions& options) {
  const std::vector<int64_t> t = Stamps(99 + bad);
  std::string extra;
  for (int i = 0; i < bad; ++i) extra += std::to_string(t[99 + i]) + ",absent.png\n";
  data.Frames("cam0", std::vector<int64_t>(t.begin(), t.begin() + 99), extra);
  data.Frames("cam1", std::vector<int64_t>(t.begin(), t.begin() + 99));
  return EurocDataset(data.root(), options).Summarize();
}

TEST(EurocDatasetTest, RejectedFractionThreshold) {
  const SyntheticDataset data;
  EurocReadOptions options;
  options.max_rejected_fraction = 0.01;
  EXPECT_NO_THROW(SummaryWithBadRows(data, 1, options).Enforce(options));  // 1 of 100
  const EurocSummary summary = SummaryWithBadRows(data, 2, options);       // 2 of 101
  try {
    summary.Enforce(options);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string csv = data.Csv("cam0").string();
    EXPECT_EQ(std::string(e.what()),
              csv +
                  ": 99 accepted, 2 rejected (2 missing file); more than 1 % of rows "
                  "rejected\n  " +
                  csv + ":101: missing image file (expected an existing file, got '" +
                  (data.mav0() / "cam0" / "data" / "absent.png").string() + "')\n  " + csv +
                  ":102: missing image file (expected an existing file, got '" +
                  (data.mav0() / "cam0" / "data" / "absent.png").string() + "')");
  }
}

TEST(EurocDatasetTest, StrictFailsOnAnyRejectAndListsEveryTable) {
  const SyntheticDataset data;
  EurocReadOptions options;
  options.strict = true;
  // One unreadable cam0 row, and cam1 has a frame cam0 lacks.
  data.Frames("cam0", Stamps(2), "bad,row\n");
  data.Frames("cam1", Stamps(3));
  const EurocSummary summary = EurocDataset(data.root(), options).Summarize();
  try {
    summary.Enforce(options);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string csv0 = data.Csv("cam0").string();
    const std::string csv1 = data.Csv("cam1").string();
    EXPECT_EQ(std::string(e.what()),
              csv0 +
                  ": 2 accepted, 1 rejected (1 bad number); strict mode allows no rejected "
                  "rows\n  " +
                  csv0 + ":4: bad timestamp in column 1 (expected an integer in ns, got 'bad')\n" +
                  "stereo pairs: 2 accepted, 1 rejected (1 unpaired); strict mode allows no "
                  "rejected rows\n  " +
                  csv1 + ":4: unpaired cam1 frame " + std::to_string(kT0 + 2 * kPeriod) +
                  " (expected a cam0 frame within 2 ms, got no further cam0 frames)");
  }
}

TEST(EurocDatasetTest, AcceptsBomCrlfAndComments) {
  const SyntheticDataset data;
  const std::vector<int64_t> t = Stamps(3);
  data.Frames("cam1", t);
  std::string rows = "\xEF\xBB\xBF#timestamp [ns],filename\r\n";
  for (int64_t stamp : t) {
    data.Image("cam0", std::to_string(stamp) + ".png");
    rows +=
        "# a comment\r\n" + std::to_string(stamp) + "," + std::to_string(stamp) + ".png\r\n\r\n";
  }
  SyntheticDataset::Write(data.Csv("cam0"), rows);
  EurocReadOptions options;
  options.strict = true;
  const EurocDataset dataset(data.mav0(), options);  // mav0 itself is accepted too
  const EurocSummary summary = dataset.Summarize();
  EXPECT_NO_THROW(summary.Enforce(options));
  EXPECT_EQ(summary.cam0.count(), 3u);
  EXPECT_EQ(summary.stereo.count(), 3u);
  StereoFrameReader reader = dataset.ReadStereo();
  StereoFrame frame;
  ASSERT_TRUE(reader.Next(&frame));
  EXPECT_EQ(frame.left_path.filename(), std::to_string(t[0]) + ".png");
}

TEST(EurocDatasetTest, SummarizesEveryStream) {
  const SyntheticDataset data;
  std::vector<int64_t> t = Stamps(6);
  t.erase(t.begin() + 2);  // one dropped frame: a 100 ms gap
  data.Frames("cam0", t);
  data.Frames("cam1", t);
  std::filesystem::create_directories(data.mav0() / "vicon0");
  std::string rows = "#timestamp,px,py,pz,qw,qx,qy,qz\n";
  for (int64_t stamp : {0, 10, 20, 40, 50}) {
    rows += std::to_string(kT0 + stamp * 1'000'000) + ",1,2,3,1,0,0,0\n";
  }
  SyntheticDataset::Write(data.mav0() / "vicon0" / "data.csv", rows);

  const EurocDataset dataset(data.root());
  ASSERT_TRUE(dataset.has_ground_truth());
  const EurocSummary summary = dataset.Summarize();
  EXPECT_EQ(summary.cam0.count(), 5u);
  EXPECT_EQ(summary.cam0.first_t_ns(), kT0);
  EXPECT_EQ(summary.cam0.duration_ns(), 5 * kPeriod);
  EXPECT_EQ(summary.cam0.largest_gap_ns(), 2 * kPeriod);
  EXPECT_EQ(summary.cam0.LongGaps(), 1u);
  EXPECT_DOUBLE_EQ(summary.cam0.MeanRateHz(), 4.0 / 0.25);
  EXPECT_EQ(summary.stereo.count(), 5u);
  EXPECT_EQ(summary.imu.count(), 5u);
  EXPECT_EQ(summary.imu.LongGaps(), 0u);
  EXPECT_EQ(summary.ground_truth_csv, data.mav0() / "vicon0" / "data.csv");
  EXPECT_EQ(summary.ground_truth_layout, GroundTruthLayout::kPose);
  EXPECT_EQ(summary.ground_truth.count(), 5u);
  // No rate for ground truth: the nominal period is the median gap (10 ms).
  EXPECT_EQ(summary.ground_truth.NominalPeriodNs(), 10'000'000);
  EXPECT_EQ(summary.ground_truth.LongGaps(), 1u);
}

TEST(EurocDatasetTest, StreamStatsEstimatesPeriodFromEarlyGaps) {
  StreamStats stats;
  int64_t t = 0;
  for (size_t i = 0; i < 3 * StreamStats::kPeriodSamples; ++i) {
    t += (i % 50 == 49) ? 40 : 10;  // a long gap every 50 samples
    stats.Add(t);
  }
  EXPECT_EQ(stats.NominalPeriodNs(), 10);
  EXPECT_EQ(stats.LongGaps(), 6u);
  EXPECT_EQ(stats.largest_gap_ns(), 40);
}

TEST(EurocDatasetTest, GroundTruthIsOptional) {
  const SyntheticDataset data;
  data.Frames("cam0", Stamps(1));
  data.Frames("cam1", Stamps(1));
  const EurocDataset dataset(data.root());
  EXPECT_FALSE(dataset.has_ground_truth());
  EXPECT_TRUE(dataset.Summarize().ground_truth_csv.empty());
  try {
    dataset.ReadGroundTruth();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              data.mav0().string() +
                  ": no ground truth (expected state_groundtruth_estimate0, vicon0 or leica0 "
                  "with data.csv)");
  }
}

std::string OpenError(const std::filesystem::path& dir) {
  try {
    EurocDataset dataset(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(EurocDatasetTest, RejectsFoldersThatAreNotDatasets) {
  const SyntheticDataset data;
  data.Frames("cam0", Stamps(1));
  data.Frames("cam1", Stamps(1));
  EXPECT_EQ(OpenError(data.root() / "nope"),
            (data.root() / "nope").string() + ": no such dataset folder");
  std::filesystem::remove(data.mav0() / "cam1" / "sensor.yaml");
  EXPECT_EQ(OpenError(data.root()),
            data.mav0().string() +
                ": not an EuRoC dataset (expected cam0, cam1 and imu0 folders with sensor.yaml "
                "and data.csv; missing cam1/sensor.yaml)");
  std::ofstream(data.mav0() / "cam1" / "sensor.yaml") << "%YAML:1.0\nsensor_type: camera\n";
  EXPECT_EQ(OpenError(data.root()),
            (data.mav0() / "cam1" / "sensor.yaml").string() + ":2:1: T_BS: missing key");
}

TEST(EurocDatasetTest, LoadsImagesAndChecksTheirSize) {
  const SyntheticDataset data;
  data.Frames("cam0", Stamps(2));
  data.Frames("cam1", Stamps(2));
  data.Image("cam1", std::to_string(kT0 + kPeriod) + ".png", 10, 6);
  const EurocDataset dataset(data.root());
  StereoFrameReader reader = dataset.ReadStereo();
  StereoFrame frame;
  cv::Mat left, right;
  ASSERT_TRUE(reader.Next(&frame));
  LoadStereoImages(frame, dataset.calibration(), &left, &right);
  EXPECT_EQ(left.size(), cv::Size(8, 6));
  EXPECT_EQ(right.type(), CV_8UC1);
  EXPECT_EQ(right.at<uint8_t>(5, 7), 7);

  ASSERT_TRUE(reader.Next(&frame));
  try {
    LoadStereoImages(frame, dataset.calibration(), &left, &right);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              frame.right_path.string() + ": image is 10x6 px, but cam1 is calibrated for 8x6 px");
  }

  SyntheticDataset::Write(frame.left_path, "not a png");
  try {
    LoadStereoImages(frame, dataset.calibration(), &left, &right);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), frame.left_path.string() + ": cannot read or decode image");
  }
}

}  // namespace
}  // namespace perch::core
