#pragma once
// The per-keyframe measurement producer role of a pipeline (DESIGN.md: frontend roles):
// zero or more per pipeline (ICP between dense clouds today; LiDAR scan to prior map,
// point+line features next). For each keyframe the tracker proposes, each producer
// appends its measurements to the keyframe's record before the backend update, with its
// own information and producer name, and reports its timings, outcome counts and log rows,
// which the run report and `<name>.csv` list without knowing the producer.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/measurements.h"
#include "core/se3.h"
#include "frontend/tracker.h"
#include "mapping/point_cloud.h"

namespace perch::frontend {

// What a producer may use for one keyframe. Payloads are null when the pipeline has none.
struct KeyframeData {
  int64_t t_ns = 0;
  // The current estimates: the backend window's keyframes and this keyframe's guess.
  const std::map<int64_t, core::SE3d>* T_world_body = nullptr;
  // Dense stereo of the keyframe in the rectified left camera frame (needs_dense_cloud()).
  const mapping::PointCloud* cloud_cam = nullptr;
  const mapping::Intensities* intensity_cam = nullptr;  // one gray level per point
};

struct ProducedMeasurements {
  std::vector<core::RelativePoseMeasurement> relative_poses;
  std::vector<StageTime> timings;     // reported as "<name>" / "<name>: <stage>"
  std::vector<std::string> outcomes;  // counted in the report under "<name>_outcomes"
  std::vector<std::string> log_rows;  // rows of <name>.csv (log_header())
};

class MeasurementProducer {
 public:
  virtual ~MeasurementProducer() = default;

  virtual std::string name() const = 0;
  virtual bool needs_dense_cloud() const = 0;
  // Header line of <name>.csv (without the newline); empty when the producer keeps no log.
  virtual std::string log_header() const = 0;
  virtual ProducedMeasurements Produce(const KeyframeData& keyframe) = 0;
  // The backend dropped keyframe t_ns: it must never be a reference again.
  virtual void KeyframeRejected(int64_t t_ns) = 0;
  // A keyframe's final estimate (it left the backend window), or a moved one (the world
  // frame changed at the visual-inertial start).
  virtual void KeyframeFinal(int64_t t_ns, const core::SE3d& T_world_body) = 0;
};

}  // namespace perch::frontend
