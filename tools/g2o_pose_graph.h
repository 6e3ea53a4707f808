#pragma once
// A pose graph in g2o's text format (VERTEX_SE3:QUAT, EDGE_SE3:QUAT, FIX), the format g2o,
// GTSAM (readG2o) and most pose-graph tools read. `perch smooth` exports the smoothed
// keyframes with an odometry edge between consecutive keyframes and every recorded
// relative-pose measurement (ICP, loop closures).
//
// Conventions: a vertex is T_world_body as "x y z qx qy qz qw"; an edge from i to j
// measures T_i^-1 T_j; its information is the 21 upper-triangular entries (row-major) of
// the 6x6 information in the tangent [dp, dtheta] (translation, then rotation vector), as
// perch's RelativePoseMeasurement and GTSAM's reader take it. g2o's own EdgeSE3 measures the
// rotation error as the quaternion's vector part (about dtheta / 2), so g2o weights the
// rotation rows 4x more than GTSAM does with the same file.

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/measurements.h"
#include "core/se3.h"

namespace perch::tools {

struct G2oVertex {
  int id = 0;
  core::SE3d T_world_body;
};

struct G2oEdge {
  int from = 0;
  int to = 0;
  core::SE3d T_from_to;
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
};

struct G2oPoseGraph {
  std::vector<G2oVertex> vertices;
  std::vector<G2oEdge> edges;
  std::vector<int> fixed;  // vertex ids held constant (the gauge)
};

// Keyframes (by stamp) as vertices 0, 1, ... in time order, the first fixed; an edge
// between consecutive keyframes with their relative pose and `odometry_information`; and
// each relative-pose measurement between two of the keyframes with its own information
// (the others are counted in *skipped). `stamps` gets each vertex's t_ns.
G2oPoseGraph BuildPoseGraph(const std::map<int64_t, core::SE3d>& T_world_body,
                            const std::vector<core::RelativePoseMeasurement>& relative_poses,
                            const Eigen::Matrix<double, 6, 6>& odometry_information,
                            std::vector<int64_t>* stamps, int* skipped);

// The file's text; numbers with 17 significant digits, so a parse gives the same doubles.
std::string G2oText(const G2oPoseGraph& graph);

// Parses VERTEX_SE3:QUAT, EDGE_SE3:QUAT and FIX lines; throws core::InputError naming
// `name` and the line for anything else or malformed (an edge's information is
// symmetrized from its upper triangle; edges must name known vertices).
G2oPoseGraph ParseG2o(std::string_view text, const std::string& name);

}  // namespace perch::tools
