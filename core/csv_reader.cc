#include "core/csv_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/input_file.h"

namespace perch::core {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// 0.05 -> "5", 0.125 -> "12.5".
std::string FormatPercent(double fraction) {
  std::ostringstream out;
  out << fraction * 100.0;
  return out.str();
}

bool IsBlankOrComment(std::string_view s) {
  s = Trim(s);
  return s.empty() || s.front() == '#';
}

}  // namespace

CsvReader::CsvReader(std::filesystem::path path, Delimiter delimiter)
    : path_(std::move(path)), delimiter_(delimiter), stream_(OpenInputFile(path_)) {}

bool CsvReader::Next() {
  while (std::getline(stream_, text_)) {
    ++line_;
    if (line_ == 1 && text_.rfind("\xEF\xBB\xBF", 0) == 0) text_.erase(0, 3);
    if (!text_.empty() && text_.back() == '\r') text_.pop_back();
    if (IsBlankOrComment(text_)) continue;
    Split();
    return true;
  }
  if (stream_.bad())
    throw InputError(path_.string() + ": read error after line " + std::to_string(line_));
  return false;
}

void CsvReader::Split() {
  fields_.clear();
  const std::string_view all(text_);
  if (delimiter_ == Delimiter::kComma) {
    size_t start = 0;
    while (true) {
      const size_t comma = all.find(',', start);
      fields_.push_back(Trim(all.substr(start, comma - start)));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    return;
  }
  size_t i = 0;
  while (i < all.size()) {
    while (i < all.size() && (all[i] == ' ' || all[i] == '\t')) ++i;
    const size_t start = i;
    while (i < all.size() && all[i] != ' ' && all[i] != '\t') ++i;
    if (i > start) fields_.push_back(all.substr(start, i - start));
  }
}

std::string CsvReader::Location() const { return path_.string() + ":" + std::to_string(line_); }

ParseStatus ParseFiniteDouble(std::string_view field, double* value) {
  field = Trim(field);
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return ParseStatus::kNotANumber;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), *value);
  if (ec == std::errc::result_out_of_range) return ParseStatus::kOutOfRange;
  if (ec != std::errc() || end != field.data() + field.size()) return ParseStatus::kNotANumber;
  if (!std::isfinite(*value)) return ParseStatus::kNonFinite;
  return ParseStatus::kOk;
}

ParseStatus ParseInt64(std::string_view field, int64_t* value) {
  field = Trim(field);
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return ParseStatus::kNotANumber;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), *value);
  if (ec == std::errc::result_out_of_range) return ParseStatus::kOutOfRange;
  if (ec != std::errc() || end != field.data() + field.size()) return ParseStatus::kNotANumber;
  return ParseStatus::kOk;
}

ParseStatus ParseSecondsToNs(std::string_view field, int64_t* t_ns) {
  field = Trim(field);
  if (field.find_first_of("eE") != std::string_view::npos) {
    double seconds = 0.0;
    const ParseStatus status = ParseFiniteDouble(field, &seconds);
    if (status != ParseStatus::kOk) return status;
    if (std::abs(seconds) > 9.2e9) return ParseStatus::kOutOfRange;
    *t_ns = static_cast<int64_t>(std::llround(seconds * 1e9));
    return ParseStatus::kOk;
  }
  const bool negative = !field.empty() && field.front() == '-';
  if (negative) field.remove_prefix(1);
  const size_t dot = field.find('.');
  const std::string_view whole = field.substr(0, dot);
  std::string_view fraction =
      dot == std::string_view::npos ? std::string_view() : field.substr(dot + 1);
  if (whole.empty() && fraction.empty()) return ParseStatus::kNotANumber;
  int64_t seconds = 0;
  if (!whole.empty()) {
    if (whole.front() == '+' || whole.front() == '-') return ParseStatus::kNotANumber;
    const ParseStatus status = ParseInt64(whole, &seconds);
    if (status != ParseStatus::kOk) return status;
  }
  int64_t nanos = 0;
  for (size_t i = 0; i < fraction.size(); ++i) {
    const char c = fraction[i];
    if (c < '0' || c > '9') return ParseStatus::kNotANumber;
    if (i < 9)
      nanos = nanos * 10 + (c - '0');
    else if (i == 9 && c >= '5')
      nanos += 1;  // round half up at 1 ns
  }
  for (size_t i = fraction.size(); i < 9; ++i) nanos *= 10;
  if (seconds > (INT64_MAX - nanos) / 1'000'000'000) return ParseStatus::kOutOfRange;
  *t_ns = seconds * 1'000'000'000 + nanos;
  if (negative) *t_ns = -*t_ns;
  return ParseStatus::kOk;
}

const char* RejectKindName(RejectKind kind) {
  switch (kind) {
    case RejectKind::kColumnCount:
      return "column count";
    case RejectKind::kBadNumber:
      return "bad number";
    case RejectKind::kNonFinite:
      return "non-finite number";
    case RejectKind::kOutOfRange:
      return "out-of-range number";
    case RejectKind::kNonIncreasingTime:
      return "non-increasing timestamp";
    case RejectKind::kDuplicateTime:
      return "duplicate timestamp";
    case RejectKind::kMissingFile:
      return "missing file";
    case RejectKind::kUnreadableImage:
      return "unreadable image";
    case RejectKind::kPathOutsideDataset:
      return "path outside dataset";
    case RejectKind::kUnpaired:
      return "unpaired";
    case RejectKind::kCount:
      break;
  }
  return "unknown";
}

void RowRejects::Reject(RejectKind kind, const std::string& location, const std::string& what,
                        const std::string& expected, const std::string& got) {
  Reject(kind, location + ": " + what + " (expected " + expected + ", got " + got + ")");
}

void RowRejects::Reject(RejectKind kind, const std::string& message) {
  ++rejected_;
  ++counts_[static_cast<size_t>(kind)];
  if (messages_.size() < kMaxMessages) messages_.push_back(message);
}

double RowRejects::RejectedFraction() const {
  const size_t total = accepted_ + rejected_;
  return total == 0 ? 0.0 : static_cast<double>(rejected_) / static_cast<double>(total);
}

std::string RowRejects::Summary() const {
  std::ostringstream out;
  out << (name_.empty() ? "rows" : name_) << ": " << accepted_ << " accepted, " << rejected_
      << " rejected";
  if (rejected_ > 0) {
    out << " (";
    bool first = true;
    for (size_t k = 0; k < counts_.size(); ++k) {
      if (counts_[k] == 0) continue;
      out << (first ? "" : ", ") << counts_[k] << " " << RejectKindName(static_cast<RejectKind>(k));
      first = false;
    }
    out << ")";
  }
  return out.str();
}

void RowRejects::Enforce(double max_rejected_fraction, bool strict, size_t total_rows) const {
  const double total = static_cast<double>(std::max(total_rows, accepted_ + rejected_));
  const bool too_many = static_cast<double>(rejected_) > max_rejected_fraction * total;
  if (rejected_ == 0 || (!strict && !too_many)) return;
  std::ostringstream out;
  out << Summary() << "; "
      << (strict ? "strict mode allows no rejected rows"
                 : "more than " + FormatPercent(max_rejected_fraction) + " % of rows rejected");
  for (const std::string& message : messages_) out << "\n  " << message;
  if (rejected_ > messages_.size()) out << "\n  ... " << rejected_ - messages_.size() << " more";
  throw InputError(out.str());
}

bool ReadNumericRow(const CsvReader& reader, size_t expected_columns, size_t first_column,
                    std::vector<double>* values, RowRejects* rejects) {
  const auto& fields = reader.fields();
  if (fields.size() != expected_columns) {
    rejects->Reject(RejectKind::kColumnCount, reader.Location(), "wrong column count",
                    std::to_string(expected_columns) + " columns", std::to_string(fields.size()));
    return false;
  }
  values->assign(fields.size(), 0.0);
  for (size_t i = first_column; i < fields.size(); ++i) {
    ParseStatus status = ParseFiniteDouble(fields[i], &(*values)[i]);
    if (status == ParseStatus::kOk && std::abs((*values)[i]) > kMaxAbsTableValue) {
      status = ParseStatus::kOutOfRange;
    }
    if (status == ParseStatus::kOk) continue;
    const std::string column = "column " + std::to_string(i + 1);
    const std::string got = "'" + std::string(fields[i]) + "'";
    if (status == ParseStatus::kOutOfRange) {
      rejects->Reject(RejectKind::kOutOfRange, reader.Location(), "value out of range in " + column,
                      "a magnitude of at most 1e9", got);
    } else if (status == ParseStatus::kNonFinite) {
      rejects->Reject(RejectKind::kNonFinite, reader.Location(), "non-finite value in " + column,
                      "a finite number", got);
    } else {
      rejects->Reject(RejectKind::kBadNumber, reader.Location(), "bad number in " + column,
                      "a number", got);
    }
    return false;
  }
  return true;
}

bool CheckIncreasingTime(const CsvReader& reader, int64_t t_ns, TimeOrder* order,
                         RowRejects* rejects) {
  if (order->has_last && t_ns <= order->last_t_ns) {
    const bool duplicate = t_ns == order->last_t_ns;
    rejects->Reject(
        duplicate ? RejectKind::kDuplicateTime : RejectKind::kNonIncreasingTime, reader.Location(),
        duplicate ? "duplicate timestamp" : "non-increasing timestamp",
        "> " + std::to_string(order->last_t_ns) + " of line " + std::to_string(order->last_line),
        std::to_string(t_ns));
    return false;
  }
  *order = {true, t_ns, reader.line()};
  return true;
}

}  // namespace perch::core
