#include "tools/option_checks.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

#include "tools/text_table.h"

namespace perch::tools {
namespace {

// "[0, 1]" or "(0, 3600]".
std::string RangeText(double min, double max, bool min_open) {
  return (min_open ? "(" : "[") + Format("%g", min) + ", " + Format("%g", max) + "]";
}

// A validator of finite numbers between min and max; CLI11 shows the range in --help.
CLI::Validator NumberIn(double min, double max, bool min_open) {
  const std::string range = RangeText(min, max, min_open);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(value)) {
          return "expected a finite number in " + range + ", got '" + text + "'";
        }
        const bool low = min_open ? !(value > min) : !(value >= min);
        if (low || !(value <= max)) return "expected a number in " + range + ", got " + text;
        return "";
      },
      range);
}

}  // namespace

CLI::Validator FiniteRange(double min, double max) { return NumberIn(min, max, false); }

CLI::Validator PositiveFinite(double max) { return NumberIn(0.0, max, true); }

CLI::Validator Count(uint64_t max) {
  const std::string range = "[0, " + std::to_string(max) + "]";
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const std::string expected = "expected a whole number in " + range + ", got '" + text + "'";
        if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos ||
            (text.size() > 1 && text.front() == '0')) {
          return expected;
        }
        errno = 0;
        const unsigned long long value = std::strtoull(text.c_str(), nullptr, 10);
        if (errno == ERANGE || value > max) return expected;
        return "";
      },
      range);
}

void AddSetOption(CLI::App* command, std::vector<std::string>* assignments) {
  command
      ->add_option("--set", *assignments,
                   "override a config key, e.g. --set backend.window.size=15 (repeatable, "
                   "applied in order after the file; the value is YAML)")
      ->type_name("KEY.PATH=VALUE")
      ->take_all()
      ->allow_extra_args(false);
}

}  // namespace perch::tools
