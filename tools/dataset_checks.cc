#include "tools/dataset_checks.h"

namespace perch::tools {

std::vector<NamedStream> Streams(const core::EurocSummary& summary) {
  std::vector<NamedStream> streams = {{"cam0", &summary.cam0, &summary.cam0_rejects},
                                      {"cam1", &summary.cam1, &summary.cam1_rejects},
                                      {"stereo pairs", &summary.stereo, &summary.stereo_rejects},
                                      {"imu0", &summary.imu, &summary.imu_rejects}};
  if (!summary.ground_truth_csv.empty()) {
    streams.push_back({"ground truth", &summary.ground_truth, &summary.ground_truth_rejects});
  }
  return streams;
}

std::string KindCounts(const core::RowRejects& rejects) {
  std::string text;
  for (size_t k = 0; k < static_cast<size_t>(core::RejectKind::kCount); ++k) {
    const auto kind = static_cast<core::RejectKind>(k);
    if (rejects.count(kind) == 0) continue;
    text += (text.empty() ? "" : ", ") + std::to_string(rejects.count(kind)) + " " +
            core::RejectKindName(kind);
  }
  return text;
}

nlohmann::json RejectsJson(const core::RowRejects& rejects) {
  nlohmann::json by_kind = nlohmann::json::object();
  for (size_t k = 0; k < static_cast<size_t>(core::RejectKind::kCount); ++k) {
    const auto kind = static_cast<core::RejectKind>(k);
    if (rejects.count(kind) > 0) by_kind[core::RejectKindName(kind)] = rejects.count(kind);
  }
  return {{"accepted", rejects.accepted()},
          {"rejected", rejects.rejected()},
          {"by_kind", by_kind},
          {"messages", rejects.messages()}};
}

nlohmann::json RejectsByTableJson(const core::EurocSummary& summary) {
  nlohmann::json tables = nlohmann::json::object();
  for (const NamedStream& stream : Streams(summary)) {
    tables[stream.name] = RejectsJson(*stream.rejects);
  }
  return tables;
}

}  // namespace perch::tools
