#include "tools/study_spec.h"

#include <algorithm>
#include <set>

#include "core/error.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;
using core::RequireConfig;

// A name that is also a folder name.
bool IsPlainName(const std::string& name) {
  return !name.empty() && name.find_first_of("/~ \t") == std::string::npos && name != "." &&
         name != "..";
}

// Absolute, so that study.json works from any directory (a Slurm task's, say).
fs::path Resolve(const fs::path& base, const std::string& path) {
  return fs::absolute(base / path).lexically_normal();
}

void RequireExists(const fs::path& path, const std::string& what) {
  if (!fs::exists(path)) throw core::InputError(what + " " + path.string() + " not found");
}

// The entry's own id with the sweep value, and its --set list with the sweep applied last.
std::vector<std::pair<std::string, std::vector<std::string>>> Variants(
    const std::string& name, const std::vector<std::string>& set, const StudySweepConfig& sweep) {
  if (sweep.key.empty()) return {{name, set}};
  std::vector<std::pair<std::string, std::vector<std::string>>> variants;
  for (const std::string& value : sweep.values) {
    std::vector<std::string> assignments = set;
    assignments.push_back(sweep.key + "=" + value);
    variants.push_back({name + "[" + sweep.key + "=" + value + "]", assignments});
  }
  return variants;
}

std::vector<int> Seeds(const StudyFlightConfig& flight) {
  std::vector<int> seeds = flight.seeds;
  if (flight.seed_range.size() == 2) {
    for (int s = flight.seed_range[0]; s <= flight.seed_range[1]; ++s) seeds.push_back(s);
  }
  return seeds;
}

}  // namespace

void StudySweepConfig::Validate() const {
  if (key.empty()) {
    RequireConfig(values.empty(), "values", "a sweep needs its key");
    return;
  }
  RequireConfig(!values.empty(), "key", "a sweep needs at least one value");
  RequireConfig(std::set<std::string>(values.begin(), values.end()).size() == values.size(),
                "values", "repeated value");
}

void StudyFlightConfig::Validate() const {
  RequireConfig(IsPlainName(name), "name", "needs a name without '/', '~' or spaces");
  RequireConfig(group.empty() || IsPlainName(group), "group",
                "needs a name without '/', '~' or spaces");
  RequireConfig(scenario.empty() != dataset.empty(), "scenario",
                "give either a scenario (perch simulate config) or a dataset");
  RequireConfig(seed_range.empty() || (seed_range.size() == 2 && seed_range[0] <= seed_range[1]),
                "seed_range", "must be [first, last] with first <= last");
  const std::vector<int> all = Seeds(*this);
  if (dataset.empty()) {
    RequireConfig(!all.empty(), "seeds", "a scenario needs seeds (seeds or seed_range)");
  } else {
    RequireConfig(all.empty() && sweep.key.empty() && set.empty() && duration_s == 0.0, "dataset",
                  "a recorded dataset takes no seeds, sweep, set or duration_s");
  }
  RequireConfig(std::set<int>(all.begin(), all.end()).size() == all.size(), "seeds",
                "repeated seed");
  RequireConfig(duration_s >= 0.0, "duration_s", "must be >= 0 (0: the scenario's)");
  core::ValidateSection("sweep", sweep);
}

void StudyPipelineConfig::Validate() const {
  RequireConfig(IsPlainName(name), "name", "needs a name without '/', '~' or spaces");
  RequireConfig(!config.empty(), "config", "needs a perch run config");
  core::ValidateSection("sweep", sweep);
}

void StudySlurmConfig::Validate() const {
  RequireConfig(cpus_per_task >= 1, "cpus_per_task", "must be at least 1");
  RequireConfig(mem_mb >= 0, "mem_mb", "must be >= 0 (0: the cluster's default)");
  RequireConfig(time_min >= 0, "time_min", "must be >= 0 (0: the partition's limit)");
}

void StudySpecConfig::Validate() const {
  RequireConfig(IsPlainName(name), "name", "needs a name without '/', '~' or spaces");
  RequireConfig(!flights.empty(), "flights", "needs at least one flight");
  RequireConfig(!pipelines.empty(), "pipelines", "needs at least one pipeline");
  std::set<std::string> names;
  for (size_t i = 0; i < flights.size(); ++i) {
    core::ValidateSection("flights[" + std::to_string(i) + "]", flights[i]);
    RequireConfig(names.insert(flights[i].name).second, "flights[" + std::to_string(i) + "].name",
                  "repeated name '" + flights[i].name + "'");
  }
  names.clear();
  for (size_t i = 0; i < pipelines.size(); ++i) {
    core::ValidateSection("pipelines[" + std::to_string(i) + "]", pipelines[i]);
    RequireConfig(names.insert(pipelines[i].name).second,
                  "pipelines[" + std::to_string(i) + "].name",
                  "repeated name '" + pipelines[i].name + "'");
  }
  RequireConfig(baseline.empty() || names.count(baseline) > 0, "baseline",
                "'" + baseline + "' is not a pipeline name");
  const std::vector<std::string>& metrics = StudyMetricNames();
  for (const std::string& metric : compare) {
    std::string all;
    for (const std::string& m : metrics) all += (all.empty() ? "" : ", ") + m;
    RequireConfig(std::find(metrics.begin(), metrics.end(), metric) != metrics.end(), "compare",
                  "unknown metric '" + metric + "' (metrics: " + all + ")");
  }
  RequireConfig(repetitions >= 1, "repetitions", "must be at least 1");
  core::ValidateSection("slurm", slurm);
}

const std::vector<std::string>& StudyMetricNames() {
  static const std::vector<std::string> kNames = {
      "keyframe_ate_m",    "frame_ate_m",   "keyframe_ate_deg", "keyframe_rpe_m",
      "keyframe_drift_pc", "processing_s",  "real_time_factor", "max_rss_mb",
      "landing_precision", "landing_recall"};
  return kNames;
}

StudySpec LoadStudySpec(const fs::path& path, const std::vector<std::string>& assignments) {
  StudySpec spec;
  spec.config = core::LoadConfigFile<StudySpecConfig>(path, assignments);
  const fs::path base = path.parent_path();
  for (const StudyFlightConfig& entry : spec.config.flights) {
    if (!entry.dataset.empty()) {
      StudyFlight flight;
      flight.id = entry.name;
      flight.group = entry.group.empty() ? entry.name : entry.group;
      flight.dataset = Resolve(base, entry.dataset);
      RequireExists(flight.dataset, "flight '" + entry.name + "': dataset");
      spec.flights.push_back(flight);
      continue;
    }
    const fs::path scenario = Resolve(base, entry.scenario);
    RequireExists(scenario, "flight '" + entry.name + "': scenario");
    const std::string group = entry.group.empty() ? entry.name : entry.group;
    for (const auto& [id, set] : Variants(entry.name, entry.set, entry.sweep)) {
      for (int seed : Seeds(entry)) {
        StudyFlight flight;
        flight.id = id + "-s" + std::to_string(seed);
        flight.group = group + id.substr(entry.name.size());  // with the sweep value
        flight.scenario = scenario;
        flight.seed = seed;
        flight.duration_s = entry.duration_s;
        flight.set = set;
        spec.flights.push_back(flight);
      }
    }
  }
  for (const StudyPipelineConfig& entry : spec.config.pipelines) {
    const fs::path config = Resolve(base, entry.config);
    RequireExists(config, "pipeline '" + entry.name + "': config");
    if (entry.name == spec.config.baseline) spec.baseline = static_cast<int>(spec.pipelines.size());
    const auto variants = Variants(entry.name, entry.set, entry.sweep);
    for (size_t k = 0; k < variants.size(); ++k) {
      StudyPipeline pipeline;
      pipeline.id = variants[k].first;
      pipeline.config = config;
      pipeline.set = variants[k].second;
      if (!entry.sweep.key.empty()) {
        pipeline.sweep_key = entry.sweep.key;
        pipeline.sweep_value = entry.sweep.values[k];
      }
      spec.pipelines.push_back(pipeline);
    }
  }
  const int repetitions = spec.config.repetitions;
  for (size_t f = 0; f < spec.flights.size(); ++f) {
    for (size_t p = 0; p < spec.pipelines.size(); ++p) {
      for (int r = 0; r < repetitions; ++r) {
        StudyCell cell;
        cell.id = spec.flights[f].id + "~" + spec.pipelines[p].id +
                  (repetitions > 1 ? "~r" + std::to_string(r + 1) : "");
        cell.flight = static_cast<int>(f);
        cell.pipeline = static_cast<int>(p);
        cell.repetition = r;
        spec.cells.push_back(cell);
      }
    }
  }
  return spec;
}

}  // namespace perch::tools
