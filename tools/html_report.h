#pragma once
// Self-contained HTML pages (report.html) for a run folder (`perch report`) and a study's
// results (CollectStudy): tables generated from the JSON files, the PNG plots inlined as
// data: URIs and, for a run, an interactive 3D view of map.ply with the keyframe
// trajectory, drawn by three.js inlined from the binary (tools/three_js.h). Nothing is
// fetched when the page is viewed.
//
// Every table cell that shows a JSON value names it: data-src (the file) and data-ptr (its
// JSON pointer), so a reader or a test can trace each number to its source.

#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace perch::tools {

// &, <, >, " and ' as character references (safe in text and in quoted attributes).
std::string HtmlEscape(std::string_view text);

// RFC 4648 base64 with padding.
std::string Base64(std::string_view bytes);

// How a cell shows a JSON value: integers in full, other numbers with 6 significant
// digits, strings escaped, null as "-".
std::string HtmlValueText(const nlohmann::json& value);

// A column: its header and the value's JSON pointer relative to the row ("/ate/rmse").
struct JsonColumn {
  std::string header;
  std::string pointer;
};

// One row per element of the array or object at `pointer` in `doc` (none if absent); for an
// object the first column is the element's key, headed `key_header`. `source` names the
// file `doc` was read from.
std::string HtmlRowsTable(const nlohmann::json& doc, const std::string& source,
                          const std::string& pointer, const std::vector<JsonColumn>& columns,
                          const std::string& key_header = "");

// A label-value table of the fields of `doc`; fields absent from it are left out.
struct JsonField {
  std::string label;
  std::string pointer;
};
std::string HtmlFieldTable(const nlohmann::json& doc, const std::string& source,
                           const std::vector<JsonField>& fields);

// A PNG file as a figure with an inline image; throws core::InputError when unreadable.
std::string HtmlPngFigure(const std::filesystem::path& png, const std::string& caption);

// A complete page around `body` (HTML).
std::string HtmlPage(const std::string& title, const std::string& body);

// At most this many map points go into a run's 3D view (every k-th point of map.ply).
inline constexpr size_t kMaxViewPoints = 200'000;

struct RunReportStats {
  size_t map_points = 0;    // in map.ply
  size_t shown_points = 0;  // in the 3D view
  size_t keyframes = 0;     // of trajectory_keyframes.tum
};

// The page of a `perch run` folder: summary, trajectory error, backend health, timing and
// landing tables from report.json and eval.json, eval.png and landing.png, and the 3D view.
// Throws core::InputError when `run_dir` holds no report.json or a file cannot be read.
std::string RunReportHtml(const std::filesystem::path& run_dir, RunReportStats* stats = nullptr);

}  // namespace perch::tools
