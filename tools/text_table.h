#pragma once
// Plain-text tables for terminal reports: columns padded to their widest cell.

#include <ostream>
#include <string>
#include <vector>

namespace perch::tools {

// printf-style formatting of one number, e.g. Format("%.3f", x); Fixed(x, 3) is the same.
std::string Format(const char* format, double value);
std::string Fixed(double value, int decimals);

class TextTable {
 public:
  // `align` has one letter per column, 'l' or 'r' (numbers right-aligned so their digits
  // line up); columns beyond it are left-aligned.
  TextTable(std::vector<std::string> header, std::string align);
  void Row(std::vector<std::string> cells);
  // Each line starts with `indent`; columns are separated by two spaces.
  void Print(std::ostream& out, const std::string& indent = "  ") const;

 private:
  std::string align_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace perch::tools
