#pragma once
// Per-stage wall times of a run, summarized as the run report's timing table.

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace perch::tools {

struct StageSummary {
  size_t count = 0;
  double median_ms = 0.0;
  double p95_ms = 0.0;  // nearest rank
  double max_ms = 0.0;
  double total_ms = 0.0;
};

class StageTimings {
 public:
  void Add(const std::string& stage, double ms);
  // Stages in the order they were first added.
  std::vector<std::pair<std::string, StageSummary>> Summaries() const;

 private:
  std::map<std::string, std::vector<double>> samples_;
  std::vector<std::string> order_;
};

}  // namespace perch::tools
