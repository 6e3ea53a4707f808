#include "tools/study_cells.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "tools/command.h"
#include "tools/subprocess.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

fs::path CellDir(const fs::path& dir, const StudyCell& cell) { return dir / "cells" / cell.id; }

Json ExpandedJson(const StudySpec& spec) {
  Json flights = Json::array();
  for (const StudyFlight& f : spec.flights) {
    flights.push_back({{"id", f.id},
                       {"group", f.group},
                       {"scenario", f.scenario.string()},
                       {"dataset", f.dataset.string()},
                       {"seed", f.seed},
                       {"duration_s", f.duration_s},
                       {"set", f.set}});
  }
  Json pipelines = Json::array();
  for (const StudyPipeline& p : spec.pipelines) {
    pipelines.push_back({{"id", p.id},
                         {"config", p.config.string()},
                         {"set", p.set},
                         {"sweep_key", p.sweep_key},
                         {"sweep_value", p.sweep_value}});
  }
  Json cells = Json::array();
  for (const StudyCell& c : spec.cells) {
    cells.push_back({{"id", c.id},
                     {"flight", c.flight},
                     {"pipeline", c.pipeline},
                     {"repetition", c.repetition}});
  }
  return {{"name", spec.config.name},
          {"baseline", spec.baseline},
          {"compare", spec.config.compare},
          {"repetitions", spec.config.repetitions},
          {"flights", flights},
          {"pipelines", pipelines},
          {"cells", cells}};
}

Json ReadJsonFile(const fs::path& path) {
  try {
    return Json::parse(core::ReadTextFile(path));
  } catch (const Json::exception& e) {
    throw core::InputError(path.string() + ": " + e.what());
  }
}

// An exclusive lock on `path` (created if needed), released on destruction.
class FileLock {
 public:
  explicit FileLock(const fs::path& path)
      : fd_(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)) {
    if (fd_ < 0 || ::flock(fd_, LOCK_EX) != 0)
      throw core::OutputError("cannot lock " + path.string());
  }
  ~FileLock() { ::close(fd_); }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

std::string LogTail(const fs::path& log, size_t max_lines) {
  std::ifstream in(log);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    lines.push_back(line);
    if (lines.size() > max_lines) lines.erase(lines.begin());
  }
  std::string tail;
  for (const std::string& line : lines) tail += line + "\n";
  return tail;
}

// Runs one perch command; an empty string when it succeeded, else why not.
std::string RunPerch(const std::vector<std::string>& args, const fs::path& log,
                     ProcessResult* out) {
  std::vector<std::string> argv = {PerchExecutable().string()};
  argv.insert(argv.end(), args.begin(), args.end());
  std::string command;
  for (const std::string& arg : argv) command += (command.empty() ? "" : " ") + arg;
  { std::ofstream(log, std::ios::app) << "$ " << command << "\n"; }
  const ProcessResult result = RunProcess(argv, log);
  if (out != nullptr) *out = result;
  if (result.exit_code == 0) return "";
  const std::string how = result.signal != 0 ? "killed by signal " + std::to_string(result.signal)
                                             : "exit code " + std::to_string(result.exit_code);
  return "`" + command + "` failed (" + how + "):\n" + LogTail(log, 8);
}

void AddSet(const std::vector<std::string>& set, std::vector<std::string>* args) {
  for (const std::string& assignment : set) args->insert(args->end(), {"--set", assignment});
}

// The flight's dataset folder, simulated once (under a lock) when it is a scenario.
std::string EnsureFlight(const StudyFlight& flight, const fs::path& dir, const fs::path& log,
                         fs::path* dataset) {
  if (!flight.dataset.empty()) {
    *dataset = flight.dataset;
    return "";
  }
  const fs::path flights = dir / "flights";
  fs::create_directories(flights);
  *dataset = flights / flight.id;
  FileLock lock(flights / (flight.id + ".lock"));
  if (fs::exists(*dataset / "flight.json")) return "";
  std::vector<std::string> args = {"simulate",
                                   "--config",
                                   flight.scenario.string(),
                                   "--seed",
                                   std::to_string(flight.seed),
                                   "--out",
                                   dataset->string(),
                                   "--force",
                                   "--quiet"};
  if (flight.duration_s > 0.0) {
    std::ostringstream duration;
    duration.precision(17);
    duration << flight.duration_s;
    args.insert(args.end(), {"--duration", duration.str()});
  }
  AddSet(flight.set, &args);
  ProcessResult result;
  const std::string error = RunPerch(args, log, &result);
  if (!error.empty()) return error;
  core::WriteFileAtomic(*dataset / "flight.json",
                        Json({{"seed", flight.seed}, {"wall_s", result.wall_s}}).dump(2) + "\n");
  return "";
}

const Json* Find(const Json& json, std::initializer_list<const char*> path) {
  const Json* node = &json;
  for (const char* key : path) {
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &(*node)[key];
  }
  return node->is_number() ? node : nullptr;
}

// Rows {length_m, translation_percent}, as eval.json and cell.json write them.
std::map<double, double> DriftByLength(const Json& rows) {
  std::map<double, double> drift;
  for (const Json& row : rows) {
    drift[row.at("length_m").get<double>()] = row.at("translation_percent").get<double>();
  }
  return drift;
}

void ReadMetrics(const fs::path& run, CellRecord* record) {
  const Json report = ReadJsonFile(run / "report.json");
  const auto take = [&](const char* name, const Json& json,
                        std::initializer_list<const char*> path) {
    if (const Json* value = Find(json, path)) record->metrics[name] = value->get<double>();
  };
  take("keyframe_ate_m", report, {"metrics", "keyframes", "ate_translation_rmse_m"});
  take("frame_ate_m", report, {"metrics", "frames", "ate_translation_rmse_m"});
  take("keyframe_ate_deg", report, {"metrics", "keyframes", "ate_rotation_rmse_deg"});
  take("processing_s", report, {"processing_s"});
  take("real_time_factor", report, {"real_time_factor"});
  take("landing_precision", report, {"map", "truth", "estimated_poses", "precision"});
  take("landing_recall", report, {"map", "truth", "estimated_poses", "recall"});
  if (!fs::exists(run / "eval.json")) return;
  const Json eval = ReadJsonFile(run / "eval.json");  // kept: the loop reads into it
  for (const Json& estimate : eval.at("estimates")) {
    if (estimate.value("label", "") != "keyframes") continue;
    take("keyframe_rpe_m", estimate, {"rpe", "translation_m", "rmse"});
    take("keyframe_drift_pc", estimate, {"drift", "translation_percent"});
    const Json& ate = estimate.at("ate");
    if (ate.contains("t_ns") && ate.contains("translation_errors_m")) {
      const auto t_ns = ate["t_ns"].get<std::vector<int64_t>>();
      const auto errors = ate["translation_errors_m"].get<std::vector<double>>();
      for (size_t i = 0; i < std::min(t_ns.size(), errors.size()); ++i) {
        record->keyframe_errors.push_back({(t_ns[i] - t_ns[0]) * 1e-9, errors[i]});
      }
    }
    if (estimate.contains("drift")) {
      record->drift_by_length = DriftByLength(estimate["drift"].value("lengths", Json::array()));
    }
  }
}

Json RecordJson(const CellRecord& record) {
  Json drift = Json::array();
  for (const auto& [length, percent] : record.drift_by_length) {
    drift.push_back({{"length_m", length}, {"translation_percent", percent}});
  }
  return {{"status", record.ok ? "ok" : "failed"},
          {"error", record.error},
          {"metrics", record.metrics},
          {"drift_by_length", drift},
          {"keyframe_errors", record.keyframe_errors},
          {"wall_s", record.wall_s}};
}

}  // namespace

void PrepareStudyFolder(const StudySpec& spec, const fs::path& dir) {
  const fs::path manifest = dir / "study.json";
  Json expanded = ExpandedJson(spec);
  if (fs::exists(manifest)) {
    Json existing = ReadJsonFile(manifest);
    existing.erase("perch_version");
    if (existing != expanded) {
      throw core::InputError(dir.string() +
                             " holds another study (its study.json differs from this spec); "
                             "use another --out, or delete the folder to start over");
    }
    return;
  }
  if (fs::exists(dir) && !fs::is_empty(dir)) {
    throw core::InputError(dir.string() +
                           " is not empty and holds no study.json: use a new or "
                           "empty folder");
  }
  std::error_code error;
  fs::create_directories(dir / "cells", error);
  if (error) throw core::OutputError("cannot create " + dir.string() + ": " + error.message());
  core::WriteFileAtomic(dir / "spec.yaml", core::ConfigToYaml(spec.config));
  expanded["perch_version"] = kPerchVersion;
  core::WriteFileAtomic(manifest, expanded.dump(2) + "\n");
}

StudySpec ReadStudyFolder(const fs::path& dir) {
  const fs::path manifest = dir / "study.json";
  if (!fs::exists(manifest)) {
    throw core::InputError(manifest.string() +
                           " not found (not a study folder: perch study run "
                           "writes it)");
  }
  const Json json = ReadJsonFile(manifest);
  StudySpec spec;
  try {
    spec.config.name = json.at("name").get<std::string>();
    spec.config.compare = json.at("compare").get<std::vector<std::string>>();
    spec.config.repetitions = json.at("repetitions").get<int>();
    spec.baseline = json.at("baseline").get<int>();
    for (const Json& f : json.at("flights")) {
      spec.flights.push_back({f.at("id"), f.at("group"), f.at("scenario").get<std::string>(),
                              f.at("dataset").get<std::string>(), f.at("seed"), f.at("duration_s"),
                              f.at("set")});
    }
    for (const Json& p : json.at("pipelines")) {
      spec.pipelines.push_back({p.at("id"), p.at("config").get<std::string>(), p.at("set"),
                                p.at("sweep_key"), p.at("sweep_value")});
    }
    for (const Json& c : json.at("cells")) {
      spec.cells.push_back({c.at("id"), c.at("flight"), c.at("pipeline"), c.at("repetition")});
    }
  } catch (const Json::exception& e) {
    throw core::InputError(manifest.string() + ": " + e.what());
  }
  return spec;
}

CellRecord RunStudyCell(const StudySpec& spec, const fs::path& dir, int index) {
  const StudyCell& cell = spec.cells.at(index);
  const StudyFlight& flight = spec.flights.at(cell.flight);
  const StudyPipeline& pipeline = spec.pipelines.at(cell.pipeline);
  const fs::path cell_dir = CellDir(dir, cell);
  fs::create_directories(cell_dir);
  const fs::path log = cell_dir / "log.txt";
  fs::remove(cell_dir / "cell.json");
  CellRecord record;
  fs::path dataset;
  record.error = EnsureFlight(flight, dir, log, &dataset);
  if (record.error.empty()) {
    std::vector<std::string> args = {"run",
                                     "--dataset",
                                     dataset.string(),
                                     "--config",
                                     pipeline.config.string(),
                                     "--out",
                                     (cell_dir / "run").string(),
                                     "--force",
                                     "--quiet"};
    AddSet(pipeline.set, &args);
    ProcessResult result;
    record.error = RunPerch(args, log, &result);
    record.wall_s = result.wall_s;
    if (record.error.empty()) {
      record.metrics["max_rss_mb"] = result.max_rss_mb;
      try {
        ReadMetrics(cell_dir / "run", &record);
        record.ok = true;
      } catch (const std::exception& e) {
        record.error = std::string("reading the run's results: ") + e.what();
      }
    }
  }
  core::WriteFileAtomic(cell_dir / "cell.json", RecordJson(record).dump(2) + "\n");
  return record;
}

std::optional<CellRecord> ReadCellRecord(const fs::path& dir, const StudyCell& cell) {
  const fs::path path = CellDir(dir, cell) / "cell.json";
  if (!fs::exists(path)) return std::nullopt;
  const Json json = ReadJsonFile(path);
  CellRecord record;
  try {
    record.ok = json.at("status") == "ok";
    record.error = json.at("error").get<std::string>();
    record.metrics = json.at("metrics").get<std::map<std::string, double>>();
    record.drift_by_length = DriftByLength(json.at("drift_by_length"));
    record.keyframe_errors =
        json.at("keyframe_errors").get<std::vector<std::pair<double, double>>>();
    record.wall_s = json.at("wall_s").get<double>();
  } catch (const Json::exception& e) {
    throw core::InputError(path.string() + ": " + e.what());
  }
  return record;
}

}  // namespace perch::tools
