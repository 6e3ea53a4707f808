#include "tools/study_slurm.h"

#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/config.h"
#include "core/error.h"
#include "tools/subprocess.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

// A folder for this submission: slurm/1, slurm/2, ...
fs::path NewSubmissionDir(const fs::path& dir) {
  for (int n = 1;; ++n) {
    const fs::path candidate = dir / "slurm" / std::to_string(n);
    if (fs::exists(candidate)) continue;
    fs::create_directories(candidate);
    return candidate;
  }
}

std::string JobScript(const StudySpec& spec, const fs::path& dir, const fs::path& submission,
                      size_t tasks) {
  const StudySlurmConfig& slurm = spec.config.slurm;
  std::ostringstream script;
  script << "#!/bin/bash\n"
         << "#SBATCH --job-name=perch-" << spec.config.name << "\n"
         << "#SBATCH --array=1-" << tasks << "\n"
         << "#SBATCH --output=" << (submission / "task-%a.out").string() << "\n"
         << "#SBATCH --cpus-per-task=" << slurm.cpus_per_task << "\n";
  if (slurm.mem_mb > 0) script << "#SBATCH --mem=" << slurm.mem_mb << "\n";
  if (slurm.time_min > 0) script << "#SBATCH --time=" << slurm.time_min << "\n";
  if (!slurm.partition.empty()) script << "#SBATCH --partition=" << slurm.partition << "\n";
  for (const std::string& option : slurm.options) script << "#SBATCH " << option << "\n";
  script << "cell=$(sed -n \"${SLURM_ARRAY_TASK_ID}p\" '" << (submission / "cells.txt").string()
         << "')\n"
         << "exec '" << PerchExecutable().string() << "' study cell --study '" << dir.string()
         << "' --cell \"$cell\"\n";
  return script.str();
}

}  // namespace

std::string SubmitSlurmArray(const StudySpec& spec, const fs::path& dir,
                             const std::vector<int>& cells, bool wait) {
  const fs::path sbatch = FindProgram("sbatch");
  const fs::path absolute = fs::absolute(dir);
  const fs::path submission = NewSubmissionDir(absolute);
  std::string lines;
  for (int cell : cells) lines += spec.cells.at(cell).id + "\n";
  core::WriteFileAtomic(submission / "cells.txt", lines);
  core::WriteFileAtomic(submission / "job.sh", JobScript(spec, absolute, submission, cells.size()));
  std::vector<std::string> argv = {sbatch.string(), "--parsable"};
  if (wait) argv.push_back("--wait");
  argv.push_back((submission / "job.sh").string());
  const fs::path log = submission / "sbatch.log";
  RunProcess(argv, log);
  const std::string output = core::ReadTextFile(log);
  // --parsable prints "jobid[;cluster]" first; with --wait a failed task makes the exit
  // code nonzero, which the cells' records already tell.
  const std::string job = output.substr(0, output.find_first_of(";\n"));
  if (job.empty() || job.find_first_not_of("0123456789") != std::string::npos) {
    throw core::InputError("sbatch refused the job (" + log.string() + "): " + output);
  }
  return job;
}

}  // namespace perch::tools
