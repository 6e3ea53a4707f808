#pragma once
// What `perch info` and `perch run` both say about a dataset's tables, so that the two
// report rejected rows the same way.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/csv_reader.h"
#include "core/euroc_dataset.h"

namespace perch::tools {

struct NamedStream {
  const char* name;
  const core::StreamStats* stats;
  const core::RowRejects* rejects;
};

// cam0, cam1, stereo pairs, imu0 and, when there is one, ground truth.
std::vector<NamedStream> Streams(const core::EurocSummary& summary);

// "2 missing file, 1 bad number", or "" without rejects.
std::string KindCounts(const core::RowRejects& rejects);

// accepted, rejected, by_kind, messages.
nlohmann::json RejectsJson(const core::RowRejects& rejects);

// RejectsJson of every table of Streams(summary), by stream name.
nlohmann::json RejectsByTableJson(const core::EurocSummary& summary);

}  // namespace perch::tools
