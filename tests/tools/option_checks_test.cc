// Command-line numbers: NaN, infinities, absurd magnitudes and negative counts are usage
// errors (exit 2) naming the option, in every subcommand.

#include "tools/option_checks.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tools/command.h"

namespace perch::tools {
namespace {

// The usage error of `perch <command> ARGS...`, or "" when the line parses.
std::string ParseError(void (*add_command)(CLI::App&, CommandRunner*), const char* command,
                       const std::vector<std::string>& args) {
  CLI::App app;
  CommandRunner run;
  add_command(app, &run);
  std::vector<const char*> argv = {"perch", command};
  for (const std::string& arg : args) argv.push_back(arg.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  return "";
}

std::string Check(const CLI::Validator& validator, std::string text) { return validator(text); }

TEST(OptionChecksTest, FiniteRangeRefusesNanInfinityAndOutOfRange) {
  const CLI::Validator fraction = FiniteRange(0.0, 1.0);
  EXPECT_EQ(Check(fraction, "0"), "");
  EXPECT_EQ(Check(fraction, "1"), "");
  EXPECT_EQ(Check(fraction, "0.05"), "");
  EXPECT_EQ(Check(fraction, "nan"), "expected a finite number in [0, 1], got 'nan'");
  EXPECT_EQ(Check(fraction, "-inf"), "expected a finite number in [0, 1], got '-inf'");
  EXPECT_EQ(Check(fraction, "0.5x"), "expected a finite number in [0, 1], got '0.5x'");
  EXPECT_EQ(Check(fraction, ""), "expected a finite number in [0, 1], got ''");
  EXPECT_EQ(Check(fraction, "1.5"), "expected a number in [0, 1], got 1.5");
  EXPECT_EQ(Check(fraction, "-0.1"), "expected a number in [0, 1], got -0.1");
  EXPECT_EQ(Check(FiniteRange(-1e9, 1e9), "1e13"),
            "expected a number in [-1e+09, 1e+09], got 1e13");
}

TEST(OptionChecksTest, PositiveFiniteRefusesZero) {
  EXPECT_EQ(Check(PositiveFinite(10.0), "0.5"), "");
  EXPECT_EQ(Check(PositiveFinite(10.0), "0"), "expected a number in (0, 10], got 0");
  EXPECT_EQ(Check(PositiveFinite(10.0), "nan"), "expected a finite number in (0, 10], got 'nan'");
}

TEST(OptionChecksTest, CountRefusesSignsFractionsAndOctal) {
  const CLI::Validator count = Count(100);
  EXPECT_EQ(Check(count, "0"), "");
  EXPECT_EQ(Check(count, "100"), "");
  for (const char* bad : {"-1", "+1", "1.5", "1e2", "010", "101", "", "99999999999999999999999"}) {
    EXPECT_EQ(Check(count, bad),
              "expected a whole number in [0, 100], got '" + std::string(bad) + "'");
  }
}

TEST(OptionChecksTest, InfoRefusesNanAndHugeTolerancesAndFractions) {
  EXPECT_EQ(ParseError(AddInfoCommand, "info", {"d", "--pair-tolerance-ms", "nan"}),
            "--pair-tolerance-ms: expected a finite number in [0, 1000], got 'nan'");
  EXPECT_EQ(ParseError(AddInfoCommand, "info", {"d", "--pair-tolerance-ms", "1e13"}),
            "--pair-tolerance-ms: expected a number in [0, 1000], got 1e13");
  EXPECT_EQ(ParseError(AddInfoCommand, "info", {"d", "--max-rejected-fraction", "nan"}),
            "--max-rejected-fraction: expected a finite number in [0, 1], got 'nan'");
  EXPECT_EQ(ParseError(AddInfoCommand, "info", {"d", "--pair-tolerance-ms", "2.5"}), "");
}

TEST(OptionChecksTest, RunRefusesNegativeCountsAndNan) {
  const std::vector<std::string> base = {"--dataset", "d", "--config", "c", "--out", "o"};
  const auto error = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), base.begin(), base.end());
    return ParseError(AddRunCommand, "run", extra);
  };
  EXPECT_EQ(error({"--max-frames", "-1"}),
            "--max-frames: expected a whole number in [0, 1000000000], got '-1'");
  EXPECT_EQ(error({"--max-rejected-fraction", "nan"}),
            "--max-rejected-fraction: expected a finite number in [0, 1], got 'nan'");
  EXPECT_EQ(error({"--start-time", "nan"}),
            "--start-time: expected a finite number in [0, 1e+06], got 'nan'");
  EXPECT_EQ(error({"--max-frames", "40"}), "");
}

TEST(OptionChecksTest, EvalRefusesNegativeCountsAndNan) {
  const auto error = [](std::vector<std::string> extra) {
    extra.insert(extra.begin(), {"--gt", "g", "--est", "e"});
    return ParseError(AddEvalCommand, "eval", extra);
  };
  EXPECT_EQ(error({"--align-first", "-1"}),
            "--align-first: expected a whole number in [0, 1000000000], got '-1'");
  EXPECT_EQ(error({"--rpe-delta", "nan"}),
            "--rpe-delta: expected a finite number in (0, 1e+09], got 'nan'");
  EXPECT_EQ(error({"--max-dt", "nan"}),
            "--max-dt: expected a finite number in [0, 1e+09], got 'nan'");
  EXPECT_EQ(error({"--offset", "nan"}),
            "--offset: expected a finite number in [-1e+09, 1e+09], got 'nan'");
  EXPECT_EQ(error({"--drift-lengths", "1,nan"}),
            "--drift-lengths: expected a finite number in (0, 1e+09], got 'nan'");
  EXPECT_EQ(error({"--max-rejected-fraction", "nan"}),
            "--max-rejected-fraction: expected a finite number in [0, 1], got 'nan'");
  EXPECT_EQ(error({"--offset", "-0.005", "--drift-lengths", "1,2"}), "");
}

TEST(OptionChecksTest, SimulateBoundsTheDuration) {
  EXPECT_EQ(ParseError(AddSimulateCommand, "simulate", {"--out", "o", "--duration", "1e6"}),
            "--duration: expected a number in (0, 3600], got 1e6");
  EXPECT_EQ(ParseError(AddSimulateCommand, "simulate", {"--out", "o", "--duration", "nan"}),
            "--duration: expected a finite number in (0, 3600], got 'nan'");
  EXPECT_EQ(ParseError(AddSimulateCommand, "simulate", {"--out", "o", "--duration", "30"}), "");
}

}  // namespace
}  // namespace perch::tools
