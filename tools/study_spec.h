#pragma once
// The spec of a `perch study` (YAML, validated like every config; configs/studies/): flights
// x pipelines x repetitions, expanded into cells. Paths in the spec are relative to its file.
//
//   name: drift
//   flights:                       # scenarios (perch simulate) or recorded datasets
//     - {name: short, scenario: ../sim/survey.yaml, duration_s: 30, seeds: [1, 2, 3]}
//     - {name: alt, scenario: ../sim/survey.yaml, seed_range: [1, 5],
//        sweep: {key: flight.altitude_m, values: ["3", "6", "12"]}}
//     - {name: v101, group: euroc, dataset: ../../../shared/data/euroc/V1_01_easy_micro}
//   pipelines:                     # perch run configs, with --set overrides or a sweep
//     - {name: vo, config: ../vo.yaml}
//     - {name: icp, config: ../vio_icp.yaml,
//        sweep: {key: backend.factors.icp.information_scale, values: ["1e-4", "1e-3"]}}
//   baseline: vo                   # compared with every other pipeline (default: the first)
//   compare: [keyframe_ate_m]      # metrics of the paired comparisons
//   repetitions: 1                 # runs per (flight, pipeline): > 1 only for timings
//   slurm: {cpus_per_task: 1, mem_mb: 4000, time_min: 30}   # --scheduler slurm resources
//
// A sweep makes one flight (or pipeline) per value, named `name[key=value]`, the value
// applied as `--set key=value` after the entry's own `set` list.

#include <filesystem>
#include <string>
#include <vector>

#include "core/config.h"

namespace perch::tools {

struct StudySweepConfig {
  std::string key;  // a config key path; empty: no sweep
  std::vector<std::string> values;

  template <class V>
  void Visit(V& v) {
    v("key", key);
    v("values", values);
  }
  void Validate() const;
};

struct StudyFlightConfig {
  std::string name;
  // Flights with the same group are summarized and compared together (several recorded
  // datasets, say); empty: the name.
  std::string group;
  std::string scenario;  // a perch simulate config, or
  std::string dataset;   // a recorded EuRoC/ASL dataset (no seeds)
  std::vector<int> seeds;
  std::vector<int> seed_range;   // [first, last], inclusive; added to `seeds`
  double duration_s = 0.0;       // 0: the scenario's
  std::vector<std::string> set;  // perch simulate --set
  StudySweepConfig sweep;

  template <class V>
  void Visit(V& v) {
    v("name", name);
    v("group", group);
    v("scenario", scenario);
    v("dataset", dataset);
    v("seeds", seeds);
    v("seed_range", seed_range);
    v("duration_s", duration_s);
    v("set", set);
    v("sweep", sweep);
  }
  void Validate() const;
};

struct StudyPipelineConfig {
  std::string name;
  std::string config;
  std::vector<std::string> set;  // perch run --set
  StudySweepConfig sweep;

  template <class V>
  void Visit(V& v) {
    v("name", name);
    v("config", config);
    v("set", set);
    v("sweep", sweep);
  }
  void Validate() const;
};

// Resources of each cell's task with --scheduler slurm (sbatch options).
struct StudySlurmConfig {
  int cpus_per_task = 1;
  int mem_mb = 0;                    // 0: the cluster's default
  int time_min = 0;                  // 0: the partition's limit
  std::string partition;             // empty: the default partition
  std::vector<std::string> options;  // more sbatch options, e.g. ["--qos=short"]

  template <class V>
  void Visit(V& v) {
    v("cpus_per_task", cpus_per_task);
    v("mem_mb", mem_mb);
    v("time_min", time_min);
    v("partition", partition);
    v("options", options);
  }
  void Validate() const;
};

struct StudySpecConfig {
  std::string name = "study";
  std::vector<StudyFlightConfig> flights;
  std::vector<StudyPipelineConfig> pipelines;
  std::string baseline;  // empty: the first pipeline
  std::vector<std::string> compare = {"keyframe_ate_m"};
  int repetitions = 1;
  StudySlurmConfig slurm;

  template <class V>
  void Visit(V& v) {
    v("name", name);
    v("flights", flights);
    v("pipelines", pipelines);
    v("baseline", baseline);
    v("compare", compare);
    v("repetitions", repetitions);
    v("slurm", slurm);
  }
  void Validate() const;
};

// One flight of the study: a scenario at one seed (and sweep value), or a dataset.
struct StudyFlight {
  std::string id;  // unique, a folder name: short-s3, alt[flight.altitude_m=6]-s1, euroc
  std::string
      group;  // the entry's group and sweep value, without the seed: what seeds average over
  std::filesystem::path scenario;
  std::filesystem::path dataset;
  int seed = 0;
  double duration_s = 0.0;
  std::vector<std::string> set;
};

struct StudyPipeline {
  std::string id;  // vo, icp[backend.factors.icp.information_scale=1e-4]
  std::filesystem::path config;
  std::vector<std::string> set;
  std::string sweep_key, sweep_value;  // empty without a sweep
};

struct StudyCell {
  std::string id;  // <flight id>~<pipeline id>[~r<repetition>]
  int flight = 0;
  int pipeline = 0;
  int repetition = 0;
};

struct StudySpec {
  StudySpecConfig config;
  std::vector<StudyFlight> flights;
  std::vector<StudyPipeline> pipelines;
  std::vector<StudyCell> cells;
  int baseline = 0;  // index into pipelines
};

// The metrics a cell reports (tools/study_cells.h), in table order.
const std::vector<std::string>& StudyMetricNames();

// Loads, validates and expands a spec; throws core::ConfigError (positions in the file) and
// core::InputError (a missing scenario, dataset or pipeline config).
StudySpec LoadStudySpec(const std::filesystem::path& path,
                        const std::vector<std::string>& assignments = {});

}  // namespace perch::tools
