#include "core/trajectory_metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/time.h"

namespace perch::core {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

double RotationAngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * kRadToDeg;
}

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

// Cumulative distance along the positions, starting at 0 (evo's accumulated_distances).
std::vector<double> AccumulatedDistances(const Trajectory& poses) {
  std::vector<double> distances(poses.size(), 0.0);
  for (size_t k = 1; k < poses.size(); ++k) {
    distances[k] =
        distances[k - 1] +
        (poses[k].T_world_body.translation() - poses[k - 1].T_world_body.translation()).norm();
  }
  return distances;
}

// For each i, the j > i whose coordinate difference is nearest `delta` (the first such j
// on ties, like numpy's argmin), kept when within `tolerance`. `coordinate` must not
// decrease.
std::vector<IndexPair> NearestDeltaPairs(const std::vector<double>& coordinate, double delta,
                                         double tolerance) {
  std::vector<IndexPair> pairs;
  for (size_t i = 0; i + 1 < coordinate.size(); ++i) {
    const auto begin = coordinate.begin() + static_cast<std::ptrdiff_t>(i + 1);
    const auto end = coordinate.end();
    const double base = coordinate[i];
    const auto miss = [&](std::vector<double>::const_iterator it) {
      return std::abs((*it - base) - delta);
    };
    auto best =
        std::lower_bound(begin, end, delta, [base](double c, double d) { return c - base < d; });
    if (best != begin) {
      // The last value below the target; its plateau's first index comes first in argmin.
      const auto below = std::lower_bound(begin, best, *(best - 1));
      if (best == end || miss(below) <= miss(best)) best = below;
    }
    if (miss(best) > tolerance) continue;
    pairs.emplace_back(i, static_cast<size_t>(best - coordinate.begin()));
  }
  return pairs;
}

std::vector<IndexPair> FramePairs(size_t n, size_t delta, bool all_pairs) {
  std::vector<IndexPair> pairs;
  const size_t step = all_pairs ? 1 : delta;
  for (size_t i = 0; i + delta < n; i += step) pairs.emplace_back(i, i + delta);
  return pairs;
}

// evo's consecutive path pairs: an index is taken where the path since the previous
// index (initially since pose 0) reaches delta; pairs join successive indices.
std::vector<IndexPair> ConsecutivePathPairs(const Trajectory& poses, double delta) {
  std::vector<size_t> ids;
  double path = 0.0;
  for (size_t k = 0; k < poses.size(); ++k) {
    if (k > 0) {
      path +=
          (poses[k].T_world_body.translation() - poses[k - 1].T_world_body.translation()).norm();
    }
    if (path >= delta) {
      ids.push_back(k);
      path = 0.0;
    }
  }
  std::vector<IndexPair> pairs;
  for (size_t k = 0; k + 1 < ids.size(); ++k) pairs.emplace_back(ids[k], ids[k + 1]);
  return pairs;
}

std::vector<IndexPair> ConsecutiveTimePairs(const Trajectory& poses, int64_t delta_ns) {
  std::vector<IndexPair> pairs;
  size_t i = 0;
  for (size_t j = 1; j < poses.size(); ++j) {
    if (poses[j].t_ns - poses[i].t_ns < delta_ns) continue;
    pairs.emplace_back(i, j);
    i = j;
  }
  return pairs;
}

ErrorStats StatsOrEmpty(const std::vector<double>& errors) {
  return errors.empty() ? ErrorStats() : ComputeStats(errors);
}

}  // namespace

ErrorStats ComputeStats(const std::vector<double>& errors) {
  if (errors.empty()) throw DegenerateInputError("no errors to summarize (no matched poses)");
  ErrorStats stats;
  const double n = static_cast<double>(errors.size());
  stats.count = errors.size();
  double sum = 0.0;
  double sum_squares = 0.0;
  for (const double e : errors) {
    sum += e;
    sum_squares += e * e;
  }
  // The readers bound every coordinate (kMaxAbsTableValue), so this takes poses built in
  // code; a report must never show inf or nan.
  if (!std::isfinite(sum_squares)) {
    throw DegenerateInputError("the errors are not finite: the poses are too far apart to compare");
  }
  stats.mean = sum / n;
  stats.rmse = std::sqrt(sum_squares / n);
  double sum_deviations = 0.0;
  for (const double e : errors) sum_deviations += (e - stats.mean) * (e - stats.mean);
  stats.std = std::sqrt(sum_deviations / n);
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  const size_t mid = sorted.size() / 2;
  stats.median = sorted.size() % 2 == 1 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
  stats.min = sorted.front();
  stats.max = sorted.back();
  return stats;
}

AbsoluteErrors ComputeAbsoluteErrors(const MatchedTrajectories& matched, bool with_rotation) {
  AbsoluteErrors errors;
  for (size_t k = 0; k < matched.estimate.size(); ++k) {
    const SE3d& P = matched.estimate[k].T_world_body;
    const SE3d& Q = matched.ground_truth[k].T_world_body;
    errors.translation_m.push_back((P.translation() - Q.translation()).norm());
    if (with_rotation) {
      errors.rotation_deg.push_back(RotationAngleDeg(P.quaternion(), Q.quaternion()));
    }
  }
  errors.translation = ComputeStats(errors.translation_m);
  errors.rotation = StatsOrEmpty(errors.rotation_deg);
  return errors;
}

const char* DeltaUnitName(DeltaUnit unit) {
  switch (unit) {
    case DeltaUnit::kFrames:
      return "frames";
    case DeltaUnit::kSeconds:
      return "s";
    case DeltaUnit::kMeters:
      return "m";
  }
  return "unknown";
}

std::vector<IndexPair> SelectRpePairs(const Trajectory& poses, const RpeOptions& options) {
  const double delta = options.delta;
  if (!(delta > 0.0) || !std::isfinite(delta)) {
    throw DegenerateInputError("RPE delta must be a positive number, got " + Number(delta));
  }
  switch (options.unit) {
    case DeltaUnit::kFrames: {
      if (delta != std::floor(delta)) {
        throw DegenerateInputError("RPE delta in frames must be an integer, got " + Number(delta));
      }
      return FramePairs(poses.size(), static_cast<size_t>(delta), options.all_pairs);
    }
    case DeltaUnit::kMeters: {
      if (!options.all_pairs) return ConsecutivePathPairs(poses, delta);
      return NearestDeltaPairs(AccumulatedDistances(poses), delta,
                               options.relative_tolerance * delta);
    }
    case DeltaUnit::kSeconds: {
      const int64_t delta_ns = SecondsToNs(delta);
      if (!options.all_pairs) return ConsecutiveTimePairs(poses, delta_ns);
      // Offsets from the first pose in ns are integers, exact in a double.
      std::vector<double> offsets_ns;
      for (const StampedPose& pose : poses) {
        offsets_ns.push_back(static_cast<double>(pose.t_ns - poses.front().t_ns));
      }
      const double delta_ns_d = static_cast<double>(delta_ns);
      return NearestDeltaPairs(offsets_ns, delta_ns_d, options.relative_tolerance * delta_ns_d);
    }
  }
  return {};
}

RelativeErrors ComputeRelativeErrors(const MatchedTrajectories& matched,
                                     const RpeOptions& options) {
  RelativeErrors errors;
  errors.pairs = SelectRpePairs(matched.estimate, options);
  if (errors.pairs.empty()) {
    throw DegenerateInputError(
        "RPE: no pose pairs are " + Number(options.delta) + " " + DeltaUnitName(options.unit) +
        " apart (estimate: " + std::to_string(matched.estimate.size()) + " matched poses, path " +
        Number(PathLength(matched.estimate)) + " m)");
  }
  for (const auto& [i, j] : errors.pairs) {
    const SE3d Q_rel =
        matched.ground_truth[i].T_world_body.inverse() * matched.ground_truth[j].T_world_body;
    const SE3d P_rel =
        matched.estimate[i].T_world_body.inverse() * matched.estimate[j].T_world_body;
    const SE3d E = Q_rel.inverse() * P_rel;
    errors.translation_m.push_back(E.translation().norm());
    errors.rotation_deg.push_back(RotationAngleDeg(Q_rel.quaternion(), P_rel.quaternion()));
  }
  errors.translation = ComputeStats(errors.translation_m);
  errors.rotation = ComputeStats(errors.rotation_deg);
  return errors;
}

double PathLength(const Trajectory& trajectory) {
  return trajectory.empty() ? 0.0 : AccumulatedDistances(trajectory).back();
}

std::vector<double> DefaultDriftLengths(double path_length_m) {
  if (path_length_m >= 800.0) return {100, 200, 300, 400, 500, 600, 700, 800};
  std::vector<double> lengths;
  for (const double length : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0}) {
    if (length <= path_length_m) lengths.push_back(length);
  }
  return lengths;
}

DriftTable ComputeDrift(const MatchedTrajectories& matched, const DriftOptions& options) {
  const Trajectory& gt = matched.ground_truth;
  const Trajectory& est = matched.estimate;
  const std::vector<double> distances = AccumulatedDistances(gt);
  const size_t step = std::max<size_t>(options.step_frames, 1);
  DriftTable table;
  double sum_translation = 0.0;
  double sum_rotation = 0.0;
  for (const double length : options.lengths_m) {
    DriftRow row;
    row.length_m = length;
    for (size_t first = 0; first < gt.size(); first += step) {
      const auto last_it = std::upper_bound(distances.begin() + static_cast<std::ptrdiff_t>(first),
                                            distances.end(), distances[first] + length);
      if (last_it == distances.end()) break;  // later starts reach even less far
      const size_t last = static_cast<size_t>(last_it - distances.begin());
      const SE3d Q_rel = gt[first].T_world_body.inverse() * gt[last].T_world_body;
      const SE3d P_rel = est[first].T_world_body.inverse() * est[last].T_world_body;
      const SE3d E = P_rel.inverse() * Q_rel;
      const double translation = E.translation().norm() / length;
      const double rotation = RotationAngleDeg(P_rel.quaternion(), Q_rel.quaternion()) / length;
      row.translation_percent += translation;
      row.rotation_deg_per_m += rotation;
      sum_translation += translation;
      sum_rotation += rotation;
      ++row.num_segments;
    }
    if (row.num_segments == 0) continue;
    const double n = static_cast<double>(row.num_segments);
    row.translation_percent *= 100.0 / n;
    row.rotation_deg_per_m /= n;
    table.num_segments += row.num_segments;
    table.rows.push_back(row);
  }
  if (table.num_segments > 0) {
    const double n = static_cast<double>(table.num_segments);
    table.translation_percent = 100.0 * sum_translation / n;
    table.rotation_deg_per_m = sum_rotation / n;
  }
  return table;
}

}  // namespace perch::core
