#include "tools/progress.h"

#include <unistd.h>

#include <cstdio>
#include <utility>

namespace perch::tools {

ProgressReporter::ProgressReporter(bool enabled, std::string verb, std::string past,
                                   std::string unit)
    : enabled_(enabled),
      terminal_(isatty(STDERR_FILENO) == 1),
      verb_(std::move(verb)),
      past_(std::move(past)),
      unit_(std::move(unit)),
      start_(Clock::now()) {}

void ProgressReporter::operator()(size_t done, size_t total) {
  if (!enabled_ || total == 0) return;
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  const double rate = elapsed > 0.0 ? static_cast<double>(done) / elapsed : 0.0;
  const double eta = rate > 0.0 ? static_cast<double>(total - done) / rate : 0.0;
  if (terminal_) {
    if (done < total && elapsed - last_draw_s_ < 0.1) return;
    last_draw_s_ = elapsed;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(kWidth * done / total);
    std::fprintf(stderr, "\r%s [%s%s] %zu/%zu %s, %.1f %s/s, %.0f s left ", verb_.c_str(),
                 std::string(filled, '#').c_str(), std::string(kWidth - filled, '.').c_str(), done,
                 total, unit_.c_str(), rate, unit_.c_str(), eta);
    if (done == total) std::fprintf(stderr, "\n");
    return;
  }
  const size_t tenth = done * 10 / total;
  if (tenth == last_tenth_) return;
  last_tenth_ = tenth;
  std::fprintf(stderr, "%s %zu/%zu %s (%zu%%), %.1f %s/s\n", past_.c_str(), done, total,
               unit_.c_str(), tenth * 10, rate, unit_.c_str());
}

}  // namespace perch::tools
