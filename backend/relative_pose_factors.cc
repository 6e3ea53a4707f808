#include "backend/relative_pose_factors.h"

#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "factors/relative_pose_factor.h"
#include "factors/robust_loss.h"

namespace perch::backend {
namespace {

constexpr const char* kRejected = "rejected_relative_poses";
constexpr const char* kFixedFrom = "fixed_from_relative_poses";

class RelativePoseFactors : public PoseConstraintBuilder {
 public:
  RelativePoseFactors(const FactorsConfig& factors, FactorGraph* graph, HealthCounters* counters)
      : icp_(factors.icp), counters_(counters) {
    graph->SetSourceEnabled(FactorSource::kIcp, icp_.enabled);
    counters_->pose_constraints[kRejected] = 0;
    counters_->pose_constraints[kFixedFrom] = 0;
  }

  void AddFactors(const KeyframeInput& input, PoseBlocks& poses, FactorGraph* graph) override {
    for (const core::RelativePoseMeasurement& measurement : input.relative_poses) {
      if (!Add(measurement, poses, graph)) ++counters_->pose_constraints[kRejected];
    }
  }

 private:
  struct Route {
    const RelativePoseFactorConfig* config;
    FactorSource source;
  };
  // The producer's config section and source (only ICP produces relative poses so far).
  Route RouteOf(core::Producer producer) const {
    switch (producer) {
      case core::Producer::kIcp:
        return {&icp_, FactorSource::kIcp};
    }
    return {&icp_, FactorSource::kIcp};  // not reached: recordings check the producer
  }

  bool Add(const core::RelativePoseMeasurement& m, PoseBlocks& poses, FactorGraph* graph) {
    double* from = poses.Find(m.t_from_ns);
    double* to = poses.Find(m.t_to_ns);
    const bool fixed_from = from == nullptr && m.loop_closure;
    if ((from == nullptr && !fixed_from) || to == nullptr || m.t_from_ns == m.t_to_ns ||
        !m.T_from_to.allFinite() || !m.information.allFinite() ||
        (m.loop_closure && (!m.T_world_from || !m.T_world_from->allFinite()))) {
      return false;
    }
    const Route route = RouteOf(m.producer);
    const core::Matrix6d information = m.information * route.config->information_scale;
    std::unique_ptr<ceres::CostFunction> cost;
    try {
      cost.reset(fixed_from ? factors::RelativePoseFactor::CreateFromFixed(*m.T_world_from,
                                                                           m.T_from_to, information)
                            : factors::RelativePoseFactor::Create(m.T_from_to, information));
    } catch (const core::DegenerateInputError&) {
      return false;
    }
    if (fixed_from) ++counters_->pose_constraints[kFixedFrom];
    const std::vector<double*> blocks =
        fixed_from ? std::vector<double*>{to} : std::vector<double*>{from, to};
    graph->AddFactor(route.source, std::move(cost),
                     std::unique_ptr<ceres::LossFunction>(factors::MakeLoss(route.config->loss)),
                     blocks);
    return true;
  }

  RelativePoseFactorConfig icp_;
  HealthCounters* counters_;
};

// Smallest encoding of one measurement, for GetCount.
constexpr size_t kRelativePoseBytes = 2 * 8 + 7 * 8 + 36 * 8 + 3;

}  // namespace

std::unique_ptr<PoseConstraintBuilder> MakeRelativePoseFactors(const FactorsConfig& factors,
                                                               FactorGraph* graph,
                                                               HealthCounters* counters) {
  return std::make_unique<RelativePoseFactors>(factors, graph, counters);
}

void EncodeRelativePoses(const KeyframeInput& input, core::ByteWriter* w) {
  w->PutCount(input.relative_poses.size());
  for (const core::RelativePoseMeasurement& m : input.relative_poses) {
    w->Put(m.t_from_ns);
    w->Put(m.t_to_ns);
    w->PutPose(m.T_from_to);
    w->PutDoubles(m.information.data(), 36);
    w->Put(static_cast<uint8_t>(m.producer));
    w->PutFlag(m.loop_closure);
    w->PutFlag(m.T_world_from.has_value());
    if (m.T_world_from) w->PutPose(*m.T_world_from);
  }
}

void DecodeRelativePoses(core::ByteReader* r, KeyframeInput* input) {
  input->relative_poses.resize(r->GetCount(kRelativePoseBytes));
  for (core::RelativePoseMeasurement& m : input->relative_poses) {
    m.t_from_ns = r->Get<int64_t>();
    m.t_to_ns = r->Get<int64_t>();
    m.T_from_to = r->GetPose();
    r->GetFinite(m.information.data(), 36);
    const size_t at = r->offset();
    const uint8_t producer = r->Get<uint8_t>();
    if (producer >= core::kNumProducers) r->Fail(at, "producer " + std::to_string(producer));
    m.producer = static_cast<core::Producer>(producer);
    m.loop_closure = r->GetFlag();
    if (r->GetFlag()) m.T_world_from = r->GetPose();
  }
}

}  // namespace perch::backend
