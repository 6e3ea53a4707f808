#pragma once
// The factor graph: owns the ceres::Problem, attaches the pose manifold to pose blocks,
// tags every factor with the frontend it came from, and applies first-estimate Jacobians.
//
// Factors are counted by source (backend/backend_config.h), and a source can be switched off (an
// ablation): its factors are removed and later ones are not added. Switching it on again only
// affects factors added afterwards.
//
// First-estimate Jacobians (factors/fej_cost_function.h): FreezeLinearizationPoint copies a
// block's current value; from then on every factor touching the block, existing or new,
// is evaluated through a FejCostFunction that takes its Jacobians at the frozen values (or
// through the factor's own FirstEstimateCostFunction::WithFrozenValues when it has one).
//
// Ownership: the graph, not the problem, owns cost and loss functions, so a factor can be
// re-wrapped (remove and re-add its residual block) without rebuilding its cost function.
// State blocks are owned by the caller and must stay at fixed addresses.
//
// Determinism: factors get increasing ids; everything that visits several factors does so
// in id order (Ceres' per-block residual sets are hash sets).

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "backend/backend_config.h"
#include "factors/fej_cost_function.h"

namespace perch::backend {

// Number of factors per source, indexed by static_cast<int>(FactorSource).
struct FactorCounts {
  std::array<int, kNumFactorSources> count{};

  int operator[](FactorSource source) const { return count[static_cast<int>(source)]; }
  int Total() const;
};

using FactorId = uint64_t;

class FactorGraph {
 public:
  FactorGraph();
  FactorGraph(const FactorGraph&) = delete;
  FactorGraph& operator=(const FactorGraph&) = delete;
  ~FactorGraph();

  // State blocks. A pose block (7 doubles) gets factors::PoseManifold.
  void AddPoseBlock(double* pose);
  void AddVectorBlock(double* values, int size);
  bool HasBlock(const double* block) const;
  // Removes the block and every factor touching it.
  void RemoveBlock(double* block);
  void SetBlockConstant(double* block, bool constant);

  // Adds a factor over `blocks` (already added). Returns nullopt when the source is
  // switched off; the cost and loss are then discarded. `loss` may be null.
  std::optional<FactorId> AddFactor(FactorSource source, std::unique_ptr<ceres::CostFunction> cost,
                                    std::unique_ptr<ceres::LossFunction> loss,
                                    const std::vector<double*>& blocks);
  void RemoveFactor(FactorId id);
  // Replaces a factor's cost function (same blocks), e.g. after IMU re-integration.
  void ReplaceCostFunction(FactorId id, std::unique_ptr<ceres::CostFunction> cost);
  bool HasFactor(FactorId id) const { return factors_.count(id) > 0; }
  FactorSource Source(FactorId id) const;
  // The factor's own cost function (not the FEJ decorator).
  const ceres::CostFunction& CostFunctionOf(FactorId id) const;
  const std::vector<double*>& BlocksOf(FactorId id) const;
  // Factors touching `block`, in id order.
  std::vector<FactorId> FactorsOfBlock(double* block) const;
  // Maps a residual block of the problem back to its factor (nullopt if unknown).
  std::optional<FactorId> FactorOfResidualBlock(ceres::ResidualBlockId residual) const;

  FactorCounts Counts() const { return counts_; }
  int NumFactors(FactorSource source) const { return counts_[source]; }

  // Ablation switch (see the header comment).
  void SetSourceEnabled(FactorSource source, bool enabled);
  bool IsSourceEnabled(FactorSource source) const { return enabled_[static_cast<int>(source)]; }

  // FEJ: freezes the blocks at their current values (already frozen ones keep theirs).
  void FreezeLinearizationPoints(const std::vector<double*>& blocks);
  bool IsFrozen(const double* block) const { return frozen_.count(block) > 0; }
  // The frozen value (nullptr when not frozen).
  const double* FrozenValue(const double* block) const;

  ceres::Problem& problem() { return *problem_; }
  const ceres::Problem& problem() const { return *problem_; }

 private:
  struct Factor {
    FactorSource source = FactorSource::kVisual;
    std::unique_ptr<ceres::CostFunction> cost;
    std::unique_ptr<ceres::CostFunction> fej;  // set when a block is frozen
    std::unique_ptr<ceres::LossFunction> loss;
    std::vector<double*> blocks;
    ceres::ResidualBlockId residual = nullptr;
  };

  void AddResidualBlock(Factor* factor);
  void RemoveResidualBlock(Factor* factor);

  std::unique_ptr<ceres::Problem> problem_;
  std::unordered_map<FactorId, Factor> factors_;
  std::unordered_map<ceres::ResidualBlockId, FactorId> factor_of_residual_;
  std::unordered_map<const double*, std::vector<double>> frozen_;
  FactorCounts counts_;
  std::array<bool, kNumFactorSources> enabled_;
  FactorId next_id_ = 0;
};

}  // namespace perch::backend
