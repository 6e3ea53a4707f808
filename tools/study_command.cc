// perch study: drift-comparison studies over flights x pipelines x seeds (tools/study_spec.h),
// run locally by a pool of workers, resumable, aggregated into tables and plots
// (tools/study_report.h).
//
//   perch study run SPEC.yaml --out STUDY [-j N | --scheduler slurm [--wait]] [--set k=v]
//   perch study cell --study STUDY --cell ID   one cell, as a worker runs it
//   perch study status STUDY                   cells ok, failed (with their errors), pending
//   perch study collect STUDY                  the results from the finished cells

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "core/error.h"
#include "tools/command.h"
#include "tools/option_checks.h"
#include "tools/study_cells.h"
#include "tools/study_report.h"
#include "tools/study_slurm.h"
#include "tools/study_spec.h"
#include "tools/text_table.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

struct StudyOptions {
  std::string spec_path;
  std::string study_dir;
  std::string cell_id;
  std::vector<std::string> assignments;
  int jobs = 1;
  bool slurm = false;
  bool wait = false;
  bool quiet = false;
};

std::string Duration(double seconds) {
  const int s = static_cast<int>(std::lround(seconds));
  return std::to_string(s / 60) + ":" + (s % 60 < 10 ? "0" : "") + std::to_string(s % 60);
}

std::string CellLine(const CellRecord& record) {
  if (!record.ok) return "FAILED";
  const auto ate = record.metrics.find("keyframe_ate_m");
  return ate == record.metrics.end() ? "ok"
                                     : "ok, keyframe ATE " + Fixed(ate->second * 1e3, 2) + " mm";
}

// The cells without an ok record.
std::vector<int> PendingCells(const StudySpec& spec, const fs::path& dir) {
  std::vector<int> pending;
  for (size_t i = 0; i < spec.cells.size(); ++i) {
    const std::optional<CellRecord> record = ReadCellRecord(dir, spec.cells[i]);
    if (!record || !record->ok) pending.push_back(static_cast<int>(i));
  }
  return pending;
}

// Runs the pending cells on `jobs` workers, printing each as it finishes.
void RunLocally(const StudySpec& spec, const fs::path& dir, const std::vector<int>& pending,
                int jobs, bool quiet) {
  std::atomic<size_t> next{0};
  std::mutex print;
  int done = 0;
  const auto start = std::chrono::steady_clock::now();
  const auto work = [&] {
    for (size_t k = next++; k < pending.size(); k = next++) {
      const CellRecord record = RunStudyCell(spec, dir, pending[k]);
      std::lock_guard<std::mutex> lock(print);
      ++done;
      if (quiet) continue;
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double eta = elapsed / done * static_cast<double>(pending.size() - done);
      std::cerr << "[" << done << "/" << pending.size() << "] " << spec.cells[pending[k]].id << ": "
                << CellLine(record) << " (" << Fixed(record.wall_s, 1) << " s; elapsed "
                << Duration(elapsed) << ", ETA " << Duration(eta) << ")\n";
      if (!record.ok) std::cerr << record.error;
    }
  };
  std::vector<std::thread> workers;
  for (int w = 0; w < std::min<int>(jobs, static_cast<int>(pending.size())); ++w) {
    workers.emplace_back(work);
  }
  for (std::thread& worker : workers) worker.join();
}

int RunStudy(const StudyOptions& options) {
  const StudySpec spec = LoadStudySpec(options.spec_path, options.assignments);
  const fs::path dir = options.study_dir;
  PrepareStudyFolder(spec, dir);
  const std::vector<int> pending = PendingCells(spec, dir);
  if (!options.quiet) {
    std::cerr << "study " << spec.config.name << ": " << spec.cells.size() << " cells ("
              << spec.flights.size() << " flights x " << spec.pipelines.size() << " pipelines x "
              << spec.config.repetitions << "), " << pending.size() << " to run "
              << (options.slurm ? "as a Slurm array job"
                                : "on " + std::to_string(options.jobs) + " workers")
              << "\n";
  }
  if (options.slurm && !pending.empty()) {
    const std::string job = SubmitSlurmArray(spec, dir, pending, options.wait);
    std::cerr << "submitted array job " << job << " (" << pending.size() << " tasks)\n";
    if (!options.wait) {
      std::cout << "job " << job << ": follow it with perch study status " << dir.string()
                << ", then perch study collect " << dir.string() << "\n";
      return kExitOk;
    }
  } else if (!pending.empty()) {
    RunLocally(spec, dir, pending, options.jobs, options.quiet);
  }
  CollectStudy(spec, dir, std::cout);
  const StudyProgress progress = CountCells(spec, dir);
  const int failed = progress.failed + progress.pending;
  if (failed == 0) return kExitOk;
  std::cerr << "error: " << failed << " cells did not finish (perch study status " << dir.string()
            << " lists them; perch study run again re-runs them)\n";
  return kExitDegenerate;
}

int RunCell(const StudyOptions& options) {
  const StudySpec spec = ReadStudyFolder(options.study_dir);
  for (size_t i = 0; i < spec.cells.size(); ++i) {
    if (spec.cells[i].id != options.cell_id) continue;
    const CellRecord record = RunStudyCell(spec, options.study_dir, static_cast<int>(i));
    std::cout << options.cell_id << ": " << CellLine(record) << "\n" << record.error;
    return record.ok ? kExitOk : kExitDegenerate;
  }
  throw core::InputError("no cell '" + options.cell_id + "' in " + options.study_dir +
                         " (cells are listed in its study.json)");
}

int ShowStatus(const StudyOptions& options) {
  const StudySpec spec = ReadStudyFolder(options.study_dir);
  const StudyProgress progress = CountCells(spec, options.study_dir);
  std::cout << "study " << spec.config.name << ": " << spec.cells.size() << " cells, "
            << progress.ok << " ok, " << progress.failed << " failed, " << progress.pending
            << " pending\n";
  for (const StudyCell& cell : spec.cells) {
    const std::optional<CellRecord> record = ReadCellRecord(options.study_dir, cell);
    if (record && !record->ok) std::cout << "failed " << cell.id << ":\n" << record->error;
  }
  return kExitOk;
}

int Collect(const StudyOptions& options) {
  CollectStudy(ReadStudyFolder(options.study_dir), options.study_dir, std::cout);
  return kExitOk;
}

}  // namespace

void AddStudyCommand(CLI::App& app, CommandRunner* run) {
  auto options = std::make_shared<StudyOptions>();
  CLI::App* study = app.add_subcommand(
      "study", "Drift-comparison studies: flights x pipelines x seeds, resumable, with statistics");
  study->require_subcommand(1);

  CLI::App* start = study->add_subcommand(
      "run", "Run a study spec's missing or failed cells, then collect the results");
  start
      ->add_option("spec", options->spec_path, "study spec (YAML), e.g. configs/studies/drift.yaml")
      ->required();
  start
      ->add_option("--out", options->study_dir,
                   "study folder (created; an existing one of the same study is resumed)")
      ->required();
  start->add_option("-j,--jobs", options->jobs, "cells run at once")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  start
      ->add_option("--scheduler", options->slurm,
                   "local: a pool of -j workers; slurm: one sbatch array job, one task per cell")
      ->transform(
          CLI::CheckedTransformer(std::map<std::string, bool>{{"local", false}, {"slurm", true}})
              .description(""))
      ->type_name("local|slurm")
      ->default_str("local");
  start->add_flag(
      "--wait", options->wait,
      "slurm: wait for the array job to end, then collect (else return once submitted)");
  AddSetOption(start, &options->assignments);
  start->add_flag("--quiet", options->quiet, "no progress on stderr");
  start->callback([options, run] { *run = [options] { return RunStudy(*options); }; });

  CLI::App* cell =
      study->add_subcommand("cell", "Run one cell of a study folder (what a worker runs)");
  cell->add_option("--study", options->study_dir, "study folder")->required();
  cell->add_option("--cell", options->cell_id, "cell id (study.json lists them)")->required();
  cell->callback([options, run] { *run = [options] { return RunCell(*options); }; });

  CLI::App* status = study->add_subcommand("status", "Count a study's cells; list the failed ones");
  status->add_option("study", options->study_dir, "study folder")->required();
  status->callback([options, run] { *run = [options] { return ShowStatus(*options); }; });

  CLI::App* collect =
      study->add_subcommand("collect", "Aggregate a study's finished cells into tables and plots");
  collect->add_option("study", options->study_dir, "study folder")->required();
  collect->callback([options, run] { *run = [options] { return Collect(*options); }; });
}

}  // namespace perch::tools
