#pragma once
// Progress of long work on stderr: a bar redrawn in place on a terminal; elsewhere (logs,
// CI) a line every 10 %.

#include <chrono>
#include <cstddef>
#include <string>

namespace perch::tools {

class ProgressReporter {
 public:
  // `verb` and `past` name the work ("rendering" / "rendered"), `unit` what is counted.
  ProgressReporter(bool enabled, std::string verb, std::string past, std::string unit);

  void operator()(size_t done, size_t total);

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_;
  bool terminal_;
  std::string verb_;
  std::string past_;
  std::string unit_;
  Clock::time_point start_;
  double last_draw_s_ = -1.0;
  size_t last_tenth_ = 0;
};

}  // namespace perch::tools
