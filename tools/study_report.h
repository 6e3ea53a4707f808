#pragma once
// Aggregation of a study's finished cells into STUDY/results/:
//   cells.csv                    one row per cell: status and every metric
//   summary.{csv,json,md,tex}    per flight group x pipeline x metric: n, mean, std, median,
//                                min, max over seeds (repetitions of a flight averaged first)
//   comparisons.{csv,json,md,tex} every pipeline against the baseline on the same flights,
//                                for the spec's `compare` metrics: mean and median
//                                difference, bootstrap 95 % interval, wins, Wilcoxon p
//   <metric>-<group>.png         box plots of the compared metrics per pipeline
//   drift-<group>.png            keyframe drift [%] against segment length, mean and range
//   ate-over-time-<group>.png    keyframe ATE over time, mean and range over seeds
//   sweep-<pipeline>-<metric>.png  a compared metric against a swept numeric parameter
//   report.html                  the summary and comparison tables and the plots, one
//                                self-contained page (tools/html_report.h)
// A flight group is a flight entry (and sweep value) over its seeds.

#include <filesystem>
#include <ostream>

#include "tools/study_spec.h"

namespace perch::tools {

struct StudyProgress {
  int ok = 0;
  int failed = 0;
  int pending = 0;
};

// Counts the cells by state.
StudyProgress CountCells(const StudySpec& spec, const std::filesystem::path& dir);

// Writes the results from the cells that finished ok (the others are listed as missing)
// and prints the summary table; throws core::OutputError when a file cannot be written.
void CollectStudy(const StudySpec& spec, const std::filesystem::path& dir, std::ostream& out);

}  // namespace perch::tools
