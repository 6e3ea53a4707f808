#pragma once
// Strict, streaming reader for the text tables perch reads (EuRoC CSVs, TUM and KITTI
// trajectories). Accepts a UTF-8 BOM, CRLF line ends, blank lines and `#` comment lines.
// Fields are parsed with std::from_chars and must be consumed entirely. Bad rows are not
// repaired: callers reject them through RowRejects, which counts them by kind and keeps
// their messages in the form `file:line: what (expected X, got Y)`.

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace perch::core {

enum class Delimiter { kComma, kWhitespace };

class CsvReader {
 public:
  // Throws InputError when the file cannot be opened.
  explicit CsvReader(std::filesystem::path path, Delimiter delimiter = Delimiter::kComma);

  // Advances to the next data row; false at the end of the file.
  bool Next();

  const std::vector<std::string_view>& fields() const { return fields_; }
  // 1-based line number of the current row in the file.
  int line() const { return line_; }
  // "file:line" of the current row.
  std::string Location() const;
  const std::filesystem::path& path() const { return path_; }

 private:
  void Split();

  std::filesystem::path path_;
  Delimiter delimiter_;
  std::ifstream stream_;
  std::string text_;
  std::vector<std::string_view> fields_;
  int line_ = 0;
};

// Full-field parsers (surrounding spaces allowed). ParseFiniteDouble rejects nan/inf.
enum class ParseStatus { kOk, kNotANumber, kNonFinite, kOutOfRange };
ParseStatus ParseFiniteDouble(std::string_view field, double* value);
ParseStatus ParseInt64(std::string_view field, int64_t* value);
// Decimal seconds ("1403715273.262142976") to integer nanoseconds without going through a
// double, so 19-digit timestamps survive exactly; exponent forms fall back to a double.
ParseStatus ParseSecondsToNs(std::string_view field, int64_t* t_ns);

enum class RejectKind {
  kColumnCount,
  kBadNumber,
  kNonFinite,
  kOutOfRange,
  kNonIncreasingTime,
  kDuplicateTime,
  kMissingFile,
  kUnreadableImage,
  kPathOutsideDataset,
  kUnpaired,
  kCount  // number of kinds, not a kind
};
const char* RejectKindName(RejectKind kind);

// Counts accepted and rejected rows of one table and keeps the first messages.
class RowRejects {
 public:
  static constexpr size_t kMaxMessages = 20;

  explicit RowRejects(std::string table_name = {}) : name_(std::move(table_name)) {}

  void Accept() { ++accepted_; }
  // `location` is "file:line"; message becomes "location: what (expected X, got Y)".
  void Reject(RejectKind kind, const std::string& location, const std::string& what,
              const std::string& expected, const std::string& got);
  // With a message composed elsewhere (an InputError's what()).
  void Reject(RejectKind kind, const std::string& message);

  size_t accepted() const { return accepted_; }
  size_t rejected() const { return rejected_; }
  size_t count(RejectKind kind) const { return counts_[static_cast<size_t>(kind)]; }
  double RejectedFraction() const;
  const std::vector<std::string>& messages() const { return messages_; }
  const std::string& name() const { return name_; }

  // One line: "name: N rows accepted, M rejected (K column count, ...)".
  std::string Summary() const;
  // Throws InputError with the summary and messages when any row was rejected in strict
  // mode, or when more than `max_rejected_fraction` of the rows were rejected. A table
  // checked while it is being read passes its final size as `total_rows`, so that the
  // fraction is over the whole table.
  void Enforce(double max_rejected_fraction, bool strict, size_t total_rows = 0) const;

 private:
  std::string name_;
  size_t accepted_ = 0;
  size_t rejected_ = 0;
  std::array<size_t, static_cast<size_t>(RejectKind::kCount)> counts_{};
  std::vector<std::string> messages_;
};

// Largest magnitude of a value in a numeric row. Positions, velocities, quaternions, IMU
// readings and biases all stay far below it (the Earth's radius is 6.4e6 m), and squares
// and sums of such values cannot overflow, so metrics computed from them stay finite.
constexpr double kMaxAbsTableValue = 1e9;

// Reads fields [first_column, expected_columns) of the current row into `values` (which
// gets expected_columns entries; skipped leading ones are 0). All must be finite numbers
// of magnitude at most kMaxAbsTableValue. Rejects the row and returns false on a wrong
// column count or a bad number.
bool ReadNumericRow(const CsvReader& reader, size_t expected_columns, size_t first_column,
                    std::vector<double>* values, RowRejects* rejects);

// The last accepted timestamp of a table and its line. The rejection message names that
// line: after one clock jump every later good row is rejected, and only this points at
// the row that jumped.
struct TimeOrder {
  bool has_last = false;
  int64_t last_t_ns = 0;
  int last_line = 0;
};

// Checks that `t_ns` follows the last accepted stamp strictly; rejects the row otherwise
// ("expected > T of line N"). `order` is updated on success.
bool CheckIncreasingTime(const CsvReader& reader, int64_t t_ns, TimeOrder* order,
                         RowRejects* rejects);

}  // namespace perch::core
