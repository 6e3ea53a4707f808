// The HTML pages' building blocks and a run page made from a synthetic run folder.

#include "tools/html_report.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/trajectory_io.h"
#include "mapping/ply_io.h"
#include "tests/support/test_data.h"
#include "tests/tools/run_support.h"
#include "tools/command.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

TEST(HtmlReportTest, EscapesMarkupAndQuotes) {
  EXPECT_EQ(HtmlEscape("<a href=\"x\">'&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;");
  EXPECT_EQ(HtmlEscape("plain text"), "plain text");
}

TEST(HtmlReportTest, Base64MatchesRfc4648) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64(std::string("\xff\x00\x80", 3)), "/wCA");
}

TEST(HtmlReportTest, ValuesKeepIntegersAndSixDigits) {
  EXPECT_EQ(HtmlValueText(Json(241)), "241");
  EXPECT_EQ(HtmlValueText(Json(0.0123456789)), "0.0123457");
  EXPECT_EQ(HtmlValueText(Json(nullptr)), "-");
  EXPECT_EQ(HtmlValueText(Json("a<b")), "a&lt;b");
}

TEST(HtmlReportTest, RowsTableNamesEveryCellsSource) {
  const Json doc = {
      {"metrics", {{"key<frames>", {{"rmse", 0.5}, {"n", 3}}}, {"frames", {{"rmse", 1.25}}}}}};
  const std::string html =
      HtmlRowsTable(doc, "report.json", "/metrics", {{"rmse", "/rmse"}, {"n", "/n"}}, "trajectory");
  EXPECT_NE(html.find("<th>key&lt;frames&gt;</th>"), std::string::npos) << html;
  EXPECT_NE(html.find("<td data-src=\"report.json\" data-ptr=\"/metrics/key&lt;frames&gt;/rmse\">"
                      "0.5</td>"),
            std::string::npos)
      << html;
  EXPECT_NE(html.find("data-ptr=\"/metrics/frames/rmse\">1.25</td><td>-</td>"), std::string::npos)
      << html;
  const Json rows = Json::array({{{"mean", 2.5}}, {{"mean", -1}}});
  const std::string array_html = HtmlRowsTable(rows, "summary.json", "", {{"mean", "/mean"}});
  EXPECT_NE(array_html.find("data-ptr=\"/1/mean\">-1</td>"), std::string::npos) << array_html;
  EXPECT_EQ(HtmlRowsTable(doc, "report.json", "/absent", {{"rmse", "/rmse"}}), "");
}

TEST(HtmlReportTest, RunPageHoldsTheReportNumbersAndAnEscapedDataset) {
  const fs::path run = test::MakeTempDir();
  const Json report = {
      {"dataset", "/data/<script>alert(1)</script>"},
      {"flight_s", 12.5},
      {"processing_s", 1.75},
      {"real_time_factor", 7.14286},
      {"counters", {{"frames", 241}, {"keyframes", 40}}},
      {"backend_health", {{"failed_solves", 2}}},
      {"metrics", {{"keyframes", {{"ate_translation_rmse_m", 0.00712}, {"matched_poses", 40}}}}},
      {"map", {{"truth", {{"estimated_poses", {{"precision", 0.97}, {"recall", 0.81}}}}}}}};
  core::WriteFileAtomic(run / "report.json", report.dump());
  mapping::PointCloud cloud;
  for (int i = 0; i < 250'000; ++i) cloud.emplace_back(0.01f * (i % 500), 0.01f * (i / 500), 0.f);
  mapping::WritePly(run / "map.ply", cloud);
  core::Trajectory keyframes(3);
  for (int i = 0; i < 3; ++i) keyframes[i].t_ns = i * 1'000'000'000LL;
  core::WriteTumTrajectory(run / "trajectory_keyframes.tum", keyframes);

  RunReportStats stats;
  const std::string html = RunReportHtml(run, &stats);
  EXPECT_EQ(stats.map_points, 250'000u);
  EXPECT_EQ(stats.shown_points, 125'000u);  // every second point
  EXPECT_EQ(stats.keyframes, 3u);
  EXPECT_EQ(html.find("<script>alert"), std::string::npos);
  EXPECT_NE(html.find("/data/&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  for (const char* cell :
       {"data-ptr=\"/real_time_factor\">7.14286</td>", "data-ptr=\"/processing_s\">1.75</td>",
        "data-ptr=\"/metrics/keyframes/ate_translation_rmse_m\">0.00712</td>",
        "data-ptr=\"/backend_health/failed_solves\">2</td>",
        "data-ptr=\"/map/truth/estimated_poses/precision\">0.97</td>",
        "data-ptr=\"/map/truth/estimated_poses/recall\">0.81</td>"}) {
    EXPECT_NE(html.find(cell), std::string::npos) << cell;
  }
  EXPECT_NE(html.find("<script type=\"importmap\">"), std::string::npos);
  // 125,000 points of 12 bytes, as base64.
  EXPECT_GT(html.size(), 4 * 125'000 * 12 / 3);
}

TEST(HtmlReportTest, RefusesAFolderWithoutReportJson) {
  const fs::path dir = test::MakeTempDir();
  EXPECT_THROW(RunReportHtml(dir), core::InputError);
  core::WriteFileAtomic(dir / "report.json", "{not json");
  EXPECT_THROW(RunReportHtml(dir), core::InputError);
}

TEST(HtmlReportTest, ReportCommandExitsWithBadInputOnANonRunFolder) {
  const fs::path dir = test::MakeTempDir();
  std::ostringstream err;
  const int code = RunCommand(
      [&dir] { return test::RunPerch(AddReportCommand, "report", {dir.string()}); }, err);
  EXPECT_EQ(code, kExitBadInput);
  EXPECT_NE(err.str().find("is not a perch run folder"), std::string::npos) << err.str();
  EXPECT_FALSE(fs::exists(dir / "report.html"));
}

TEST(HtmlReportTest, ReportCommandWritesWhereOutSays) {
  const fs::path dir = test::MakeTempDir();
  core::WriteFileAtomic(dir / "report.json", R"({"flight_s": 3.5})");
  ASSERT_EQ(test::RunPerch(AddReportCommand, "report",
                           {dir.string(), "--out", (dir / "page.html").string()}),
            kExitOk);
  EXPECT_NE(test::ReadText(dir / "page.html").find("data-ptr=\"/flight_s\">3.5</td>"),
            std::string::npos);
  EXPECT_NE(test::ReadText(dir / "page.html").find("No map.ply"), std::string::npos);
}

}  // namespace
}  // namespace perch::tools
