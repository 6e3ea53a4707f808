#include "tools/text_table.h"

#include <algorithm>
#include <cstdio>

#include "core/csv_format.h"

namespace perch::tools {

std::string Format(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

std::string Fixed(double value, int decimals) { return core::FixedDecimals(value, decimals); }

TextTable::TextTable(std::vector<std::string> header, std::string align)
    : align_(std::move(align)) {
  rows_.push_back(std::move(header));
}

void TextTable::Row(std::vector<std::string> cells) { rows_.push_back(std::move(cells)); }

void TextTable::Print(std::ostream& out, const std::string& indent) const {
  std::vector<size_t> widths;
  for (const auto& row : rows_) {
    widths.resize(std::max(widths.size(), row.size()), 0);
    for (size_t c = 0; c < row.size(); ++c) widths[c] = std::max(widths[c], row[c].size());
  }
  for (const auto& row : rows_) {
    std::string line = indent;
    for (size_t c = 0; c < row.size(); ++c) {
      const std::string pad(widths[c] - row[c].size(), ' ');
      line += (c == 0 ? "" : "  ");
      line += c < align_.size() && align_[c] == 'r' ? pad + row[c] : row[c] + pad;
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out << line << "\n";
  }
}

}  // namespace perch::tools
