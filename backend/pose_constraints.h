#pragma once
// Measurement kinds that constrain keyframe poses and own no states: relative poses today
// (backend/relative_pose_factors.h), absolute poses in a map frame next. Each kind is one
// registration in PoseConstraintKinds() (backend/pose_constraints.cc): a builder that turns
// a keyframe's measurements of the kind into factors and counts what it rejects, and the
// kind's codec in recorded measurements (docs/measurements.md). KeyframeGraph and the
// recordings only iterate over the registrations, so a new kind touches three existing
// files: keyframe_input.h (its field), backend_config.h (its FactorSource and config
// section) and pose_constraints.cc (its registration); docs/architecture.md has the list.

#include <cstdint>
#include <memory>
#include <vector>

#include "backend/backend_config.h"
#include "backend/factor_graph.h"
#include "backend/health.h"
#include "backend/keyframe_input.h"
#include "core/byte_codec.h"

namespace perch::backend {

// The keyframe pose blocks a builder may constrain.
class PoseBlocks {
 public:
  virtual ~PoseBlocks() = default;
  // The pose block of the keyframe at t_ns, or nullptr when it is not in the graph.
  virtual double* Find(int64_t t_ns) = 0;
};

class PoseConstraintBuilder {
 public:
  virtual ~PoseConstraintBuilder() = default;
  // Adds one factor per usable measurement of its kind in `input`; counts the rest.
  virtual void AddFactors(const KeyframeInput& input, PoseBlocks& poses, FactorGraph* graph) = 0;
};

struct PoseConstraintKind {
  // Sets the graph's source switches from the config and declares its counters (at 0).
  std::unique_ptr<PoseConstraintBuilder> (*make)(const FactorsConfig& factors, FactorGraph* graph,
                                                 HealthCounters* counters);
  // The kind's measurements of one keyframe in a recording, after the others.
  void (*encode)(const KeyframeInput& input, core::ByteWriter* writer);
  void (*decode)(core::ByteReader* reader, KeyframeInput* input);
};

// In registration order: the order of their factors within a keyframe and of their
// sections in a recorded keyframe.
const std::vector<PoseConstraintKind>& PoseConstraintKinds();

}  // namespace perch::backend
