#include "tools/stage_timings.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace perch::tools {

void StageTimings::Add(const std::string& stage, double ms) {
  auto [it, inserted] = samples_.try_emplace(stage);
  if (inserted) order_.push_back(stage);
  it->second.push_back(ms);
}

std::vector<std::pair<std::string, StageSummary>> StageTimings::Summaries() const {
  std::vector<std::pair<std::string, StageSummary>> out;
  for (const std::string& stage : order_) {
    std::vector<double> v = samples_.at(stage);
    std::sort(v.begin(), v.end());
    StageSummary s;
    s.count = v.size();
    s.median_ms = v[v.size() / 2];
    const size_t rank = static_cast<size_t>(std::ceil(0.95 * static_cast<double>(v.size())));
    s.p95_ms = v[std::max<size_t>(rank, 1) - 1];
    s.max_ms = v.back();
    s.total_ms = std::accumulate(v.begin(), v.end(), 0.0);
    out.emplace_back(stage, s);
  }
  return out;
}

}  // namespace perch::tools
