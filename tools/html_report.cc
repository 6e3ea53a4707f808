#include "tools/html_report.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

#include "core/config.h"
#include "core/error.h"
#include "core/trajectory_io.h"
#include "mapping/ply_io.h"
#include "tools/three_js.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// A JSON pointer's reference token for an object key (RFC 6901).
std::string PointerToken(const std::string& key) {
  std::string token;
  for (char c : key) {
    if (c == '~') {
      token += "~0";
    } else if (c == '/') {
      token += "~1";
    } else {
      token += c;
    }
  }
  return token;
}

// A cell of the value at `pointer` in `doc`, naming its source; "-" when absent.
std::string ValueCell(const Json& doc, const std::string& source, const std::string& pointer) {
  const Json::json_pointer ptr(pointer);
  if (!doc.contains(ptr)) return "<td>-</td>";
  const Json& value = doc.at(ptr);
  return "<td data-src=\"" + HtmlEscape(source) + "\" data-ptr=\"" + HtmlEscape(pointer) + "\"" +
         (value.is_string() ? " class=\"text\">" : ">") + HtmlValueText(value) + "</td>";
}

std::string HeaderRow(const std::vector<std::string>& headers) {
  std::string row = "<tr>";
  for (const std::string& header : headers) row += "<th>" + HtmlEscape(header) + "</th>";
  return row + "</tr>\n";
}

std::string Section(const std::string& title, const std::string& content) {
  return "<section>\n<h2>" + HtmlEscape(title) + "</h2>\n" + content + "</section>\n";
}

Json ReadJsonFile(const fs::path& path) {
  const std::string text = core::ReadTextFile(path);
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    throw core::InputError(path.string() + ": not JSON: " + e.what());
  }
}

// Float32 values as little-endian bytes, as a JavaScript Float32Array reads them on every
// platform a browser runs on.
std::string FloatBytes(const std::vector<float>& values) {
  std::string bytes;
  bytes.reserve(4 * values.size());
  for (float value : values) {
    uint32_t bits = 0;
    std::memcpy(&bits, &value, sizeof(bits));
    for (int shift = 0; shift < 32; shift += 8) bytes += static_cast<char>((bits >> shift) & 0xff);
  }
  return bytes;
}

struct ViewData {
  std::vector<float> points;      // x y z, relative to `center`
  std::vector<float> trajectory;  // x y z of the keyframes, relative to `center`
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
};

// Every k-th point of map.ply (k the smallest keeping at most kMaxViewPoints) and the
// keyframe positions, around the middle of their bounding box so floats keep precision.
ViewData ReadViewData(const fs::path& run_dir, RunReportStats* stats) {
  std::vector<Eigen::Vector3d> points, keyframes;
  if (fs::exists(run_dir / "map.ply")) {
    const mapping::PointCloud cloud = mapping::FiniteOnly(mapping::ReadPly(run_dir / "map.ply"));
    stats->map_points = cloud.size();
    const size_t step = std::max<size_t>(1, (cloud.size() + kMaxViewPoints - 1) / kMaxViewPoints);
    for (size_t i = 0; i < cloud.size(); i += step) points.push_back(cloud[i].cast<double>());
  }
  if (fs::exists(run_dir / "trajectory_keyframes.tum")) {
    for (const core::StampedPose& pose :
         core::ReadTrajectory(run_dir / "trajectory_keyframes.tum").poses) {
      keyframes.push_back(pose.T_world_body.translation());
    }
  }
  stats->shown_points = points.size();
  stats->keyframes = keyframes.size();
  ViewData view;
  if (points.empty() && keyframes.empty()) return view;
  Eigen::Vector3d low = Eigen::Vector3d::Constant(INFINITY), high = -low;
  for (const auto* list : {&points, &keyframes}) {
    for (const Eigen::Vector3d& p : *list) {
      low = low.cwiseMin(p);
      high = high.cwiseMax(p);
    }
  }
  view.center = 0.5 * (low + high);
  const auto relative = [&view](const std::vector<Eigen::Vector3d>& from, std::vector<float>* to) {
    for (const Eigen::Vector3d& p : from) {
      for (int k = 0; k < 3; ++k) to->push_back(static_cast<float>(p[k] - view.center[k]));
    }
  };
  relative(points, &view.points);
  relative(keyframes, &view.trajectory);
  return view;
}

std::string JsDataUri(std::string_view js) { return "data:text/javascript;base64," + Base64(js); }

// Draws the cloud coloured by height and the trajectory; z is up. Reports in
// #view3d-status and body[data-view3d] ("ok" once a frame is drawn) for readers and tests.
constexpr const char* kViewScript = R"JS(
import * as THREE from 'three';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';
const status = document.getElementById('view3d-status');
function floats(id) {
  const text = atob(document.getElementById(id).textContent.trim());
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  return new Float32Array(bytes.buffer);
}
try {
  const canvas = document.getElementById('view3d');
  const renderer = new THREE.WebGLRenderer({canvas, antialias: true, preserveDrawingBuffer: true});
  renderer.setSize(canvas.width, canvas.height, false);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x1e2228);
  const points = floats('map-points');
  const cloud = new THREE.BufferGeometry();
  cloud.setAttribute('position', new THREE.BufferAttribute(points, 3));
  // Colours span the 2nd to 98th percentile of height, so a few outliers do not flatten them.
  const heights = points.filter((_, i) => i % 3 === 2).sort();
  const zMin = heights[Math.floor(0.02 * (heights.length - 1))];
  const zMax = heights[Math.floor(0.98 * (heights.length - 1))];
  const colors = new Float32Array(points.length);
  const color = new THREE.Color();
  for (let i = 0; i < points.length; i += 3) {
    const t = zMax > zMin ? Math.min(Math.max((points[i + 2] - zMin) / (zMax - zMin), 0), 1) : 0.5;
    color.setHSL(0.7 * (1 - t), 0.85, 0.5).toArray(colors, i);
  }
  cloud.setAttribute('color', new THREE.BufferAttribute(colors, 3));
  scene.add(new THREE.Points(cloud, new THREE.PointsMaterial(
      {size: 2, sizeAttenuation: false, vertexColors: true})));
  const path = new THREE.BufferGeometry();
  path.setAttribute('position', new THREE.BufferAttribute(floats('map-trajectory'), 3));
  scene.add(new THREE.Line(path, new THREE.LineBasicMaterial({color: 0xffffff})));
  const box = new THREE.Box3().setFromBufferAttribute(cloud.getAttribute('position'));
  const keyframes = path.getAttribute('position');
  if (keyframes.count > 0) box.union(new THREE.Box3().setFromBufferAttribute(keyframes));
  const size = Math.max(box.getSize(new THREE.Vector3()).length(), 1);
  const aspect = canvas.width / canvas.height;
  const camera = new THREE.PerspectiveCamera(50, aspect, size / 1000, size * 10);
  camera.up.set(0, 0, 1);
  const center = box.getCenter(new THREE.Vector3());
  camera.position.copy(center).add(new THREE.Vector3(0.3 * size, -0.5 * size, 0.45 * size));
  const controls = new OrbitControls(camera, canvas);
  controls.target.copy(center);
  const render = () => renderer.render(scene, camera);
  controls.addEventListener('change', render);
  controls.update();
  render();
  // Where the canvas is once the images above it are laid out (tests crop screenshots).
  const place = () => {
    const rect = canvas.getBoundingClientRect();
    document.body.dataset.view3dRect = [rect.left + canvas.clientLeft, rect.top + canvas.clientTop,
                                        canvas.clientWidth, canvas.clientHeight].join(',');
  };
  if (document.readyState === 'complete') place(); else window.addEventListener('load', place);
  const z = (value) => (value + Number(canvas.dataset.centerZ)).toFixed(2);
  status.textContent = 'Colours: z from ' + z(zMin) + ' m (blue) to ' + z(zMax) +
      ' m (red), the 2nd to 98th percentile. Drawn with three.js r' + THREE.REVISION + '.';
  document.body.dataset.view3d = 'ok';
} catch (error) {
  status.textContent = 'The 3D view failed: ' + error.message;
  document.body.dataset.view3d = 'failed';
}
)JS";

std::string ViewSection(const fs::path& run_dir, RunReportStats* stats) {
  const ViewData view = ReadViewData(run_dir, stats);
  if (stats->shown_points == 0 && stats->keyframes == 0) {
    return Section("Map", "<p>No map.ply or trajectory_keyframes.tum in this run.</p>\n");
  }
  std::ostringstream html;
  html << "<p>" << stats->shown_points << " of the " << stats->map_points
       << " points of map.ply, coloured by height, and the " << stats->keyframes
       << " keyframes' trajectory (white). Drag to orbit, scroll to zoom, right-drag to pan. "
          "Centred on ("
       << HtmlValueText(view.center.x()) << ", " << HtmlValueText(view.center.y()) << ", "
       << HtmlValueText(view.center.z()) << ") m.</p>\n"
       << "<canvas id=\"view3d\" width=\"960\" height=\"540\" data-center-z=\""
       << HtmlValueText(view.center.z()) << "\"></canvas>\n"
       << "<p id=\"view3d-status\">The 3D view needs JavaScript and WebGL.</p>\n"
       << "<script type=\"application/octet-stream\" id=\"map-points\">"
       << Base64(FloatBytes(view.points)) << "</script>\n"
       << "<script type=\"application/octet-stream\" id=\"map-trajectory\">"
       << Base64(FloatBytes(view.trajectory)) << "</script>\n"
       << "<script type=\"importmap\">{\"imports\": {\"three\": \"" << JsDataUri(ThreeModuleJs())
       << "\", \"three/addons/controls/OrbitControls.js\": \"" << JsDataUri(ThreeOrbitControlsJs())
       << "\"}}</script>\n"
       << "<script type=\"module\">" << kViewScript << "</script>\n";
  return Section("Map and keyframe trajectory", html.str());
}

std::string SummarySection(const Json& report) {
  return Section(
      "Summary",
      HtmlFieldTable(report, "report.json",
                     {{"dataset", "/dataset"},
                      {"config", "/config"},
                      {"flight [s]", "/flight_s"},
                      {"processing [s]", "/processing_s"},
                      {"real-time factor", "/real_time_factor"},
                      {"wall time [s]", "/wall_s"},
                      {"frames", "/counters/frames"},
                      {"keyframes", "/counters/keyframes"},
                      {"frames without a visual pose", "/counters/frames_without_visual_pose"},
                      {"frames dead-reckoned", "/counters/frames_dead_reckoned"}}));
}

std::string ErrorSection(const Json& report, const fs::path& run_dir) {
  std::string html = HtmlRowsTable(report, "report.json", "/metrics",
                                   {{"matched poses", "/matched_poses"},
                                    {"ATE rmse [m]", "/ate_translation_rmse_m"},
                                    {"ATE rotation rmse [deg]", "/ate_rotation_rmse_deg"}},
                                   "trajectory");
  if (fs::exists(run_dir / "eval.json")) {
    html += "<p>From eval.json:</p>\n" +
            HtmlRowsTable(ReadJsonFile(run_dir / "eval.json"), "eval.json", "/estimates",
                          {{"estimate", "/label"},
                           {"alignment", "/alignment/mode"},
                           {"ATE mean [m]", "/ate/translation_m/mean"},
                           {"ATE median [m]", "/ate/translation_m/median"},
                           {"ATE max [m]", "/ate/translation_m/max"},
                           {"RPE rmse [m]", "/rpe/translation_m/rmse"},
                           {"drift [%]", "/drift/translation_percent"}});
  }
  if (fs::exists(run_dir / "eval.png")) html += HtmlPngFigure(run_dir / "eval.png", "eval.png");
  if (report.contains("metrics_errors")) {
    for (const Json& error : report["metrics_errors"]) {
      html += "<p class=\"error\">" + HtmlValueText(error) + "</p>\n";
    }
  }
  return Section("Trajectory error", html);
}

// Every counter of an object in report.json, by its key.
std::string CountersSection(const Json& report, const std::string& title,
                            const std::string& pointer) {
  std::vector<JsonField> fields;
  const Json::json_pointer ptr(pointer);
  if (report.contains(ptr)) {
    for (const auto& [key, value] : report.at(ptr).items()) {
      if (value.is_primitive()) fields.push_back({key, pointer + "/" + PointerToken(key)});
    }
  }
  return Section(title, HtmlFieldTable(report, "report.json", fields));
}

std::string TimingSection(const Json& report) {
  return Section("Timing", HtmlRowsTable(report, "report.json", "/timing",
                                         {{"stage", "/stage"},
                                          {"count", "/count"},
                                          {"median [ms]", "/median_ms"},
                                          {"p95 [ms]", "/p95_ms"},
                                          {"max [ms]", "/max_ms"},
                                          {"total [s]", "/total_s"}}));
}

std::string LandingSection(const Json& report, const fs::path& run_dir) {
  std::string html = HtmlFieldTable(report, "report.json",
                                    {{"keyframes fused", "/map/keyframes_fused"},
                                     {"voxels", "/map/voxels"},
                                     {"safe area [m^2]", "/map/safe_area_m2"},
                                     {"unsafe area [m^2]", "/map/unsafe_area_m2"},
                                     {"unknown area [m^2]", "/map/unknown_area_m2"},
                                     {"candidate sites", "/map/landing_sites"}});
  html += HtmlRowsTable(report, "report.json", "/map/truth",
                        {{"precision", "/precision"},
                         {"recall", "/recall"},
                         {"unsafe cells called safe", "/false_safe"},
                         {"flat ground, points rms [m]", "/flat_points_rms_m"},
                         {"flat ground, cells rms [m]", "/flat_cells_rms_m"}},
                        "vs landing truth, map from");
  if (fs::exists(run_dir / "landing.png")) {
    html += HtmlPngFigure(run_dir / "landing.png", "landing.png");
  }
  return Section("Landing", html);
}

}  // namespace

std::string HtmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Base64(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    uint32_t group = 0;
    for (size_t k = 0; k < 3; ++k) {
      group = group << 8 | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    }
    for (size_t k = 0; k < 4; ++k) {
      out += k <= n ? kAlphabet[(group >> (18 - 6 * k)) & 0x3f] : '=';
    }
  }
  return out;
}

std::string HtmlValueText(const Json& value) {
  if (value.is_null()) return "-";
  if (value.is_string()) return HtmlEscape(value.get<std::string>());
  if (value.is_number_float()) {
    std::ostringstream text;
    text.precision(6);
    text << value.get<double>();
    return text.str();
  }
  return HtmlEscape(value.dump());
}

std::string HtmlRowsTable(const Json& doc, const std::string& source, const std::string& pointer,
                          const std::vector<JsonColumn>& columns, const std::string& key_header) {
  const Json::json_pointer ptr(pointer);
  if (!doc.contains(ptr) || doc.at(ptr).empty()) return "";
  const Json& rows = doc.at(ptr);
  std::vector<std::string> headers;
  if (rows.is_object()) headers.push_back(key_header);
  for (const JsonColumn& column : columns) headers.push_back(column.header);
  std::string html = "<table>\n" + HeaderRow(headers);
  size_t index = 0;
  for (const auto& [key, row] : rows.items()) {
    const std::string row_pointer =
        pointer + "/" + (rows.is_object() ? PointerToken(key) : std::to_string(index++));
    html += "<tr>";
    if (rows.is_object()) html += "<th>" + HtmlEscape(key) + "</th>";
    for (const JsonColumn& column : columns) {
      html += ValueCell(doc, source, row_pointer + column.pointer);
    }
    html += "</tr>\n";
  }
  return html + "</table>\n";
}

std::string HtmlFieldTable(const Json& doc, const std::string& source,
                           const std::vector<JsonField>& fields) {
  std::string rows;
  for (const JsonField& field : fields) {
    if (!doc.contains(Json::json_pointer(field.pointer))) continue;
    rows += "<tr><th>" + HtmlEscape(field.label) + "</th>" + ValueCell(doc, source, field.pointer) +
            "</tr>\n";
  }
  return rows.empty() ? "" : "<table>\n" + rows + "</table>\n";
}

std::string HtmlPngFigure(const fs::path& png, const std::string& caption) {
  return "<figure><img alt=\"" + HtmlEscape(caption) + "\" src=\"data:image/png;base64," +
         Base64(core::ReadTextFile(png)) + "\"><figcaption>" + HtmlEscape(caption) +
         "</figcaption></figure>\n";
}

std::string HtmlPage(const std::string& title, const std::string& body) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
         HtmlEscape(title) +
         "</title>\n<style>\n"
         "body { font-family: sans-serif; margin: 1.5em auto; max-width: 1240px; color: #222; }\n"
         "table { border-collapse: collapse; margin: 0.6em 0; }\n"
         "th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; }\n"
         "td { text-align: right; font-variant-numeric: tabular-nums; }\n"
         "td.text { text-align: left; }\n"
         "img { max-width: 100%; } canvas { display: block; border: 1px solid #ccc; }\n"
         ".error { color: #a00; }\n"
         "</style>\n</head>\n<body>\n<h1>" +
         HtmlEscape(title) + "</h1>\n" + body + "</body>\n</html>\n";
}

std::string RunReportHtml(const fs::path& run_dir, RunReportStats* stats) {
  if (!fs::is_regular_file(run_dir / "report.json")) {
    throw core::InputError(run_dir.string() + " is not a perch run folder: it has no report.json");
  }
  const Json report = ReadJsonFile(run_dir / "report.json");
  RunReportStats own_stats;
  if (stats == nullptr) stats = &own_stats;
  const std::string body = SummarySection(report) + ViewSection(run_dir, stats) +
                           ErrorSection(report, run_dir) + LandingSection(report, run_dir) +
                           CountersSection(report, "Backend health", "/backend_health") +
                           CountersSection(report, "Counters", "/counters") + TimingSection(report);
  return HtmlPage("perch run report: " + run_dir.string(), body);
}

}  // namespace perch::tools
