#pragma once
// The study folder and its cells. Layout (self-describing; the same for every scheduler):
//   STUDY/study.json            the expanded spec: flights, pipelines, cells, perch version
//   STUDY/spec.yaml             the effective spec
//   STUDY/flights/<flight id>/  a simulated dataset (flight.json once complete)
//   STUDY/cells/<cell id>/      run/ (the perch run folder), log.txt, cell.json
// A cell is done when its cell.json says "ok"; a failed or interrupted cell is run again
// (its previous error stays in log.txt). Cells of one flight share its simulation, made once
// under a file lock.

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tools/study_spec.h"

namespace perch::tools {

// What a finished cell recorded.
struct CellRecord {
  bool ok = false;
  std::string error;                      // why it failed (the command and log tail)
  std::map<std::string, double> metrics;  // StudyMetricNames(); absent when not measured
  // Keyframe drift by segment length [m] -> translation [%] (KITTI devkit style).
  std::map<double, double> drift_by_length;
  // Keyframe translation error [m] (after the run's alignment) by time since the first
  // matched keyframe [s].
  std::vector<std::pair<double, double>> keyframe_errors;
  double wall_s = 0.0;
};

// Writes study.json and spec.yaml into a new or empty folder, or checks that an existing
// study folder holds the same study (same cells, flights and pipelines). Throws
// core::InputError when it holds another one.
void PrepareStudyFolder(const StudySpec& spec, const std::filesystem::path& dir);

// Reads study.json (its own expanded spec) back; throws core::InputError.
StudySpec ReadStudyFolder(const std::filesystem::path& dir);

// Runs one cell (simulating its flight first if needed) with this perch executable and
// writes its cell.json; returns what it recorded.
CellRecord RunStudyCell(const StudySpec& spec, const std::filesystem::path& dir, int cell);

// The cell's record, or nullopt when it has not finished (or never ran).
std::optional<CellRecord> ReadCellRecord(const std::filesystem::path& dir, const StudyCell& cell);

}  // namespace perch::tools
