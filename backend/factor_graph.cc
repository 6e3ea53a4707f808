#include "backend/factor_graph.h"

#include <glog/logging.h>

#include <algorithm>
#include <utility>

#include "factors/pose_manifold.h"

namespace perch::backend {

int FactorCounts::Total() const {
  int total = 0;
  for (int c : count) total += c;
  return total;
}

FactorGraph::FactorGraph() {
  ceres::Problem::Options options;
  options.enable_fast_removal = true;
  options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.manifold_ownership = ceres::TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(options);
  enabled_.fill(true);
}

// The problem goes first: it refers to the cost functions the factors own.
FactorGraph::~FactorGraph() { problem_.reset(); }

void FactorGraph::AddPoseBlock(double* pose) {
  problem_->AddParameterBlock(pose, factors::kPoseSize, factors::MakePoseManifold().release());
}

void FactorGraph::AddVectorBlock(double* values, int size) {
  problem_->AddParameterBlock(values, size);
}

bool FactorGraph::HasBlock(const double* block) const { return problem_->HasParameterBlock(block); }

void FactorGraph::RemoveBlock(double* block) {
  for (FactorId id : FactorsOfBlock(block)) RemoveFactor(id);
  problem_->RemoveParameterBlock(block);
  frozen_.erase(block);
}

void FactorGraph::SetBlockConstant(double* block, bool constant) {
  if (constant) {
    problem_->SetParameterBlockConstant(block);
  } else {
    problem_->SetParameterBlockVariable(block);
  }
}

std::optional<FactorId> FactorGraph::AddFactor(FactorSource source,
                                               std::unique_ptr<ceres::CostFunction> cost,
                                               std::unique_ptr<ceres::LossFunction> loss,
                                               const std::vector<double*>& blocks) {
  CHECK(cost != nullptr);
  if (!IsSourceEnabled(source)) return std::nullopt;
  const FactorId id = next_id_++;
  Factor& factor = factors_[id];
  factor.source = source;
  factor.cost = std::move(cost);
  factor.loss = std::move(loss);
  factor.blocks = blocks;
  AddResidualBlock(&factor);
  factor_of_residual_[factor.residual] = id;
  ++counts_.count[static_cast<int>(source)];
  return id;
}

void FactorGraph::RemoveFactor(FactorId id) {
  auto it = factors_.find(id);
  CHECK(it != factors_.end()) << "unknown factor " << id;
  RemoveResidualBlock(&it->second);
  --counts_.count[static_cast<int>(it->second.source)];
  factors_.erase(it);
}

void FactorGraph::ReplaceCostFunction(FactorId id, std::unique_ptr<ceres::CostFunction> cost) {
  Factor& factor = factors_.at(id);
  RemoveResidualBlock(&factor);
  factor.cost = std::move(cost);
  AddResidualBlock(&factor);
  factor_of_residual_[factor.residual] = id;
}

FactorSource FactorGraph::Source(FactorId id) const { return factors_.at(id).source; }

const ceres::CostFunction& FactorGraph::CostFunctionOf(FactorId id) const {
  return *factors_.at(id).cost;
}

const std::vector<double*>& FactorGraph::BlocksOf(FactorId id) const {
  return factors_.at(id).blocks;
}

std::vector<FactorId> FactorGraph::FactorsOfBlock(double* block) const {
  std::vector<ceres::ResidualBlockId> residuals;
  problem_->GetResidualBlocksForParameterBlock(block, &residuals);
  std::vector<FactorId> ids;
  ids.reserve(residuals.size());
  for (ceres::ResidualBlockId residual : residuals) ids.push_back(factor_of_residual_.at(residual));
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::optional<FactorId> FactorGraph::FactorOfResidualBlock(ceres::ResidualBlockId residual) const {
  auto it = factor_of_residual_.find(residual);
  if (it == factor_of_residual_.end()) return std::nullopt;
  return it->second;
}

void FactorGraph::SetSourceEnabled(FactorSource source, bool enabled) {
  enabled_[static_cast<int>(source)] = enabled;
  if (enabled) return;
  std::vector<FactorId> ids;
  for (const auto& [id, factor] : factors_) {
    if (factor.source == source) ids.push_back(id);
  }
  std::sort(ids.begin(), ids.end());
  for (FactorId id : ids) RemoveFactor(id);
}

void FactorGraph::FreezeLinearizationPoints(const std::vector<double*>& blocks) {
  std::vector<FactorId> touched;
  for (double* block : blocks) {
    if (IsFrozen(block)) continue;
    const int size = problem_->ParameterBlockSize(block);
    frozen_.emplace(block, std::vector<double>(block, block + size));
    const std::vector<FactorId> ids = FactorsOfBlock(block);
    touched.insert(touched.end(), ids.begin(), ids.end());
  }
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  for (FactorId id : touched) {
    Factor& factor = factors_.at(id);
    RemoveResidualBlock(&factor);
    AddResidualBlock(&factor);
    factor_of_residual_[factor.residual] = id;
  }
}

const double* FactorGraph::FrozenValue(const double* block) const {
  auto it = frozen_.find(block);
  return it == frozen_.end() ? nullptr : it->second.data();
}

void FactorGraph::AddResidualBlock(Factor* factor) {
  std::vector<const double*> frozen_values;
  std::vector<const ceres::Manifold*> manifolds;
  bool any_frozen = false;
  for (double* block : factor->blocks) {
    const double* frozen = FrozenValue(block);
    any_frozen = any_frozen || frozen != nullptr;
    frozen_values.push_back(frozen);
    manifolds.push_back(problem_->GetManifold(block));
  }
  factor->fej.reset();
  ceres::CostFunction* cost = factor->cost.get();
  if (any_frozen) {
    const auto* native =
        dynamic_cast<const factors::FirstEstimateCostFunction*>(factor->cost.get());
    if (native != nullptr) {
      factor->fej = native->WithFrozenValues(frozen_values);
    } else {
      factor->fej = std::make_unique<factors::FejCostFunction>(
          factor->cost.get(), std::move(frozen_values), std::move(manifolds));
    }
    cost = factor->fej.get();
  }
  factor->residual = problem_->AddResidualBlock(cost, factor->loss.get(), factor->blocks);
}

void FactorGraph::RemoveResidualBlock(Factor* factor) {
  factor_of_residual_.erase(factor->residual);
  problem_->RemoveResidualBlock(factor->residual);
  factor->residual = nullptr;
}

}  // namespace perch::backend
