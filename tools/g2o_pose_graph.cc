#include "tools/g2o_pose_graph.h"

#include <Eigen/Geometry>
#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>

#include "core/error.h"

namespace perch::tools {
namespace {

void PutPose(const core::SE3d& T, std::ostream& out) {
  const Eigen::Vector3d& p = T.translation();
  const Eigen::Quaterniond& q = T.quaternion();
  out << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z()
      << ' ' << q.w();
}

class LineReader {
 public:
  LineReader(const std::string& line, const std::string& where) : in_(line), where_(where) {}

  double Number() {
    double value;
    if (!(in_ >> value) || !std::isfinite(value)) throw core::InputError(where_ + ": bad number");
    return value;
  }
  int Id() {
    long long id;
    if (!(in_ >> id) || id < 0 || id > 2'000'000'000) {
      throw core::InputError(where_ + ": bad vertex id");
    }
    return static_cast<int>(id);
  }
  core::SE3d Pose() {
    double v[7];
    for (double& x : v) x = Number();
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw core::InputError(where_ + ": quaternion of norm " + std::to_string(q.norm()));
    }
    return core::SE3d(q, Eigen::Vector3d(v[0], v[1], v[2]));
  }
  void End() {
    std::string extra;
    if (in_ >> extra) throw core::InputError(where_ + ": unexpected '" + extra + "'");
  }

 private:
  std::istringstream in_;
  std::string where_;
};

}  // namespace

G2oPoseGraph BuildPoseGraph(const std::map<int64_t, core::SE3d>& T_world_body,
                            const std::vector<core::RelativePoseMeasurement>& relative_poses,
                            const Eigen::Matrix<double, 6, 6>& odometry_information,
                            std::vector<int64_t>* stamps, int* skipped) {
  G2oPoseGraph graph;
  std::map<int64_t, int> id_of;
  stamps->clear();
  for (const auto& [t_ns, pose] : T_world_body) {
    const int id = static_cast<int>(graph.vertices.size());
    id_of[t_ns] = id;
    stamps->push_back(t_ns);
    graph.vertices.push_back({id, pose});
    if (id > 0) {
      const core::SE3d& previous = graph.vertices[id - 1].T_world_body;
      graph.edges.push_back({id - 1, id, previous.inverse() * pose, odometry_information});
    }
  }
  if (!graph.vertices.empty()) graph.fixed.push_back(0);
  *skipped = 0;
  for (const core::RelativePoseMeasurement& m : relative_poses) {
    const auto from = id_of.find(m.t_from_ns);
    const auto to = id_of.find(m.t_to_ns);
    if (from == id_of.end() || to == id_of.end()) {
      ++*skipped;
      continue;
    }
    graph.edges.push_back({from->second, to->second, m.T_from_to, m.information});
  }
  return graph;
}

std::string G2oText(const G2oPoseGraph& graph) {
  std::ostringstream out;
  out << std::setprecision(17);
  for (const G2oVertex& v : graph.vertices) {
    out << "VERTEX_SE3:QUAT " << v.id << ' ';
    PutPose(v.T_world_body, out);
    out << '\n';
  }
  for (const G2oEdge& e : graph.edges) {
    out << "EDGE_SE3:QUAT " << e.from << ' ' << e.to << ' ';
    PutPose(e.T_from_to, out);
    for (int r = 0; r < 6; ++r) {
      for (int c = r; c < 6; ++c) out << ' ' << e.information(r, c);
    }
    out << '\n';
  }
  for (int id : graph.fixed) out << "FIX " << id << '\n';
  return out.str();
}

G2oPoseGraph ParseG2o(std::string_view text, const std::string& name) {
  G2oPoseGraph graph;
  std::set<int> ids;
  std::istringstream lines{std::string(text)};
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    const std::string where = name + ":" + std::to_string(number);
    std::istringstream tokens(line);
    std::string tag;
    if (!(tokens >> tag)) continue;  // blank line
    LineReader r(line.substr(line.find(tag) + tag.size()), where);
    if (tag == "VERTEX_SE3:QUAT") {
      G2oVertex v;
      v.id = r.Id();
      v.T_world_body = r.Pose();
      if (!ids.insert(v.id).second) {
        throw core::InputError(where + ": vertex " + std::to_string(v.id) + " defined twice");
      }
      graph.vertices.push_back(v);
    } else if (tag == "EDGE_SE3:QUAT") {
      G2oEdge e;
      e.from = r.Id();
      e.to = r.Id();
      e.T_from_to = r.Pose();
      for (int row = 0; row < 6; ++row) {
        for (int col = row; col < 6; ++col)
          e.information(row, col) = e.information(col, row) = r.Number();
      }
      if (!ids.count(e.from) || !ids.count(e.to)) {
        throw core::InputError(where + ": edge between unknown vertices");
      }
      graph.edges.push_back(e);
    } else if (tag == "FIX") {
      const int id = r.Id();
      if (!ids.count(id)) throw core::InputError(where + ": FIX of an unknown vertex");
      graph.fixed.push_back(id);
    } else {
      throw core::InputError(where + ": unsupported tag '" + tag +
                             "' (perch reads VERTEX_SE3:QUAT, EDGE_SE3:QUAT and FIX)");
    }
    r.End();
  }
  return graph;
}

}  // namespace perch::tools
