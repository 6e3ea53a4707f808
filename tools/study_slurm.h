#pragma once
// `perch study run --scheduler slurm`: the pending cells as one Slurm array job (sbatch
// --array, one task per cell, resources from the spec's `slurm` section). Each task runs
// `perch study cell`, so the study folder fills exactly as with the local workers; the
// submission's files are in STUDY/slurm/<n>/: job.sh, cells.txt (task k runs line k),
// task-<k>.out, sbatch.log.

#include <filesystem>
#include <string>
#include <vector>

#include "tools/study_spec.h"

namespace perch::tools {

// Submits the cells (indices into spec.cells) and returns the job id; with `wait`, returns
// once every task has ended (sbatch --wait). Throws core::InputError when sbatch is missing
// or refuses the job (its message included).
std::string SubmitSlurmArray(const StudySpec& spec, const std::filesystem::path& dir,
                             const std::vector<int>& cells, bool wait);

}  // namespace perch::tools
