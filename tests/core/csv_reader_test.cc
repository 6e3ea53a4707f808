#include "core/csv_reader.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::core {
namespace {

std::filesystem::path WriteFile(const std::string& name, const std::string& text) {
  const auto path = test::MakeTempDir() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(CsvReaderTest, SkipsBomCrlfBlankAndCommentLines) {
  const auto path = WriteFile("a.csv", "\xEF\xBB\xBF#header\r\n\r\n1, 2 ,3\r\n  # note\n4,5,6");
  CsvReader reader(path);
  ASSERT_TRUE(reader.Next());
  EXPECT_EQ(reader.line(), 3);
  ASSERT_EQ(reader.fields().size(), 3u);
  EXPECT_EQ(reader.fields()[1], "2");
  ASSERT_TRUE(reader.Next());
  EXPECT_EQ(reader.line(), 5);
  EXPECT_EQ(reader.fields()[2], "6");
  EXPECT_FALSE(reader.Next());
  EXPECT_EQ(reader.Location(), path.string() + ":5");
}

TEST(CsvReaderTest, WhitespaceDelimiterCollapsesRuns) {
  const auto path = WriteFile("t.txt", "1.0  2\t3 \n");
  CsvReader reader(path, Delimiter::kWhitespace);
  ASSERT_TRUE(reader.Next());
  EXPECT_EQ(reader.fields(), (std::vector<std::string_view>{"1.0", "2", "3"}));
}

TEST(CsvReaderTest, EmptyTrailingFieldIsAField) {
  const auto path = WriteFile("e.csv", "1,2,\n");
  CsvReader reader(path);
  ASSERT_TRUE(reader.Next());
  EXPECT_EQ(reader.fields().size(), 3u);
}

TEST(CsvReaderTest, MissingFileThrows) {
  EXPECT_THROW(CsvReader(test::MakeTempDir() / "none.csv"), InputError);
}

TEST(ParseTest, FiniteDoubleRequiresFullField) {
  double v = 0;
  EXPECT_EQ(ParseFiniteDouble(" -1.5e3 ", &v), ParseStatus::kOk);
  EXPECT_EQ(v, -1500.0);
  EXPECT_EQ(ParseFiniteDouble("+2", &v), ParseStatus::kOk);
  EXPECT_EQ(ParseFiniteDouble("1.5x", &v), ParseStatus::kNotANumber);
  EXPECT_EQ(ParseFiniteDouble("", &v), ParseStatus::kNotANumber);
  EXPECT_EQ(ParseFiniteDouble("nan", &v), ParseStatus::kNonFinite);
  EXPECT_EQ(ParseFiniteDouble("-inf", &v), ParseStatus::kNonFinite);
  EXPECT_EQ(ParseFiniteDouble("1e999", &v), ParseStatus::kOutOfRange);
}

TEST(ParseTest, Int64) {
  int64_t v = 0;
  EXPECT_EQ(ParseInt64("1403715273262142976", &v), ParseStatus::kOk);
  EXPECT_EQ(v, 1403715273262142976);
  EXPECT_EQ(ParseInt64("1.0", &v), ParseStatus::kNotANumber);
  EXPECT_EQ(ParseInt64("99999999999999999999", &v), ParseStatus::kOutOfRange);
}

TEST(ParseTest, SecondsToNsIsExact) {
  int64_t t = 0;
  EXPECT_EQ(ParseSecondsToNs("1403715273.262142976", &t), ParseStatus::kOk);
  EXPECT_EQ(t, 1403715273262142976);
  EXPECT_EQ(ParseSecondsToNs("12.5", &t), ParseStatus::kOk);
  EXPECT_EQ(t, 12'500'000'000);
  EXPECT_EQ(ParseSecondsToNs("7", &t), ParseStatus::kOk);
  EXPECT_EQ(t, 7'000'000'000);
  EXPECT_EQ(ParseSecondsToNs("-0.000000001", &t), ParseStatus::kOk);
  EXPECT_EQ(t, -1);
  EXPECT_EQ(ParseSecondsToNs("0.0000000015", &t), ParseStatus::kOk);
  EXPECT_EQ(t, 2);
  EXPECT_EQ(ParseSecondsToNs("1.403715e+09", &t), ParseStatus::kOk);
  EXPECT_EQ(t, 1403715000'000'000'000);
  EXPECT_EQ(ParseSecondsToNs("1.2.3", &t), ParseStatus::kNotANumber);
  EXPECT_EQ(ParseSecondsToNs(".", &t), ParseStatus::kNotANumber);
  EXPECT_EQ(ParseSecondsToNs("nan", &t), ParseStatus::kNotANumber);
}

TEST(RowRejectsTest, MessagesCountsSummaryAndEnforce) {
  RowRejects rejects("imu0");
  for (int i = 0; i < 8; ++i) rejects.Accept();
  rejects.Reject(RejectKind::kColumnCount, "f.csv:3", "wrong column count", "7 columns", "6");
  rejects.Reject(RejectKind::kNonFinite, "f.csv:9", "non-finite value in column 2",
                 "a finite number", "'nan'");
  EXPECT_EQ(rejects.messages()[0], "f.csv:3: wrong column count (expected 7 columns, got 6)");
  EXPECT_EQ(rejects.count(RejectKind::kColumnCount), 1u);
  EXPECT_EQ(rejects.rejected(), 2u);
  EXPECT_DOUBLE_EQ(rejects.RejectedFraction(), 0.2);
  EXPECT_EQ(rejects.Summary(),
            "imu0: 8 accepted, 2 rejected (1 column count, 1 non-finite number)");
  EXPECT_NO_THROW(rejects.Enforce(0.25, false));
  EXPECT_THROW(rejects.Enforce(0.1, false), InputError);
  try {
    rejects.Enforce(1.0, true);
    FAIL() << "strict mode must reject";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("strict mode allows no rejected rows"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("f.csv:9: non-finite"), std::string::npos);
  }
}

// A value of 1e300 would overflow every squared error to inf: out of range, like 1e999.
TEST(ReadNumericRowTest, RejectsEachBadKind) {
  const auto path = WriteFile("n.csv", "1,-1e9,3\n1,2\n1,x,3\n1,inf,3\n1,1e300,3\n1,2,1e999\n");
  CsvReader reader(path);
  RowRejects rejects;
  std::vector<double> values;
  ASSERT_TRUE(reader.Next());
  EXPECT_TRUE(ReadNumericRow(reader, 3, 0, &values, &rejects));
  EXPECT_EQ(values, (std::vector<double>{1, -1e9, 3}));
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(reader.Next());
    EXPECT_FALSE(ReadNumericRow(reader, 3, 0, &values, &rejects));
  }
  ASSERT_EQ(rejects.messages().size(), 5u);
  EXPECT_EQ(rejects.count(RejectKind::kOutOfRange), 2u);
  EXPECT_EQ(rejects.messages()[0],
            path.string() + ":2: wrong column count (expected 3 columns, got 2)");
  EXPECT_EQ(rejects.messages()[1],
            path.string() + ":3: bad number in column 2 (expected a number, got 'x')");
  EXPECT_EQ(
      rejects.messages()[2],
      path.string() + ":4: non-finite value in column 2 (expected a finite number, got 'inf')");
  EXPECT_EQ(rejects.messages()[3], path.string() +
                                       ":5: value out of range in column 2 (expected a magnitude "
                                       "of at most 1e9, got '1e300')");
  EXPECT_EQ(rejects.messages()[4], path.string() +
                                       ":6: value out of range in column 3 (expected a magnitude "
                                       "of at most 1e9, got '1e999')");
}

TEST(CheckIncreasingTimeTest, DuplicateAndDecreasing) {
  const auto path = WriteFile("t.csv", "a\nb\nc\nd\n");
  CsvReader reader(path);
  RowRejects rejects;
  TimeOrder order;
  const int64_t times[] = {10, 10, 5, 11};
  const bool expected[] = {true, false, false, true};
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(reader.Next());
    EXPECT_EQ(CheckIncreasingTime(reader, times[i], &order, &rejects), expected[i]);
  }
  EXPECT_EQ(rejects.count(RejectKind::kDuplicateTime), 1u);
  EXPECT_EQ(rejects.count(RejectKind::kNonIncreasingTime), 1u);
  EXPECT_EQ(rejects.messages()[0],
            path.string() + ":2: duplicate timestamp (expected > 10 of line 1, got 10)");
  EXPECT_EQ(rejects.messages()[1],
            path.string() + ":3: non-increasing timestamp (expected > 10 of line 1, got 5)");
  EXPECT_EQ(order.last_t_ns, 11);
  EXPECT_EQ(order.last_line, 4);
}

}  // namespace
}  // namespace perch::core
