#pragma once
// Headless Chromium (Debian's, installed by scripts/install_deps.sh) for the tests of the
// HTML reports, and the check that a page's table cells hold the numbers of its JSON files.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/tools/run_support.h"

namespace perch::test {

inline const std::filesystem::path kChromium = "/usr/bin/chromium";

struct ChromiumResult {
  int status = -1;
  std::string out;  // stdout: the DOM with --dump-dom
  std::string log;  // stderr: Chromium's log, console messages included
};

// Opens `page` with `args` (--dump-dom, --screenshot=...) in a fresh profile under `work`.
// As root Chromium needs --no-sandbox; WebGL without a GPU needs SwiftShader.
inline ChromiumResult RunChromium(const std::filesystem::path& page,
                                  const std::vector<std::string>& args,
                                  const std::filesystem::path& work) {
  static int runs = 0;
  const std::string run = std::to_string(++runs);
  const std::filesystem::path out = work / ("chromium-" + run + ".out");
  const std::filesystem::path log = work / ("chromium-" + run + ".log");
  std::string command = "timeout 120 " + kChromium.string() +
                        " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                        " --disable-background-networking --disable-component-update"
                        " --disable-sync --use-gl=angle --use-angle=swiftshader"
                        " --enable-unsafe-swiftshader --enable-logging=stderr --v=0"
                        " --window-size=1280,1600 --user-data-dir='" +
                        (work / ("profile-" + run)).string() + "'";
  for (const std::string& arg : args) command += " '" + arg + "'";
  command += " 'file://" + std::filesystem::absolute(page).string() + "' >'" + out.string() +
             "' 2>'" + log.string() + "'";
  ChromiumResult result;
  result.status = std::system(command.c_str());
  result.out = ReadText(out);
  result.log = ReadText(log);
  return result;
}

// The page's console messages (errors and uncaught exceptions among them), without the
// GL driver's note that reading the canvas back for a screenshot stalls it.
inline std::vector<std::string> ConsoleMessages(const std::string& log) {
  std::vector<std::string> messages;
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    if (line.find(":CONSOLE") == std::string::npos) continue;
    if (line.find("GPU stall due to ReadPixels") != std::string::npos) continue;
    messages.push_back(line);
  }
  return messages;
}

inline std::string Unescape(std::string text) {
  for (const auto& [entity, c] : std::vector<std::pair<std::string, std::string>>{
           {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&#39;", "'"}, {"&amp;", "&"}}) {
    for (size_t at = text.find(entity); at != std::string::npos; at = text.find(entity, at + 1)) {
      text.replace(at, entity.size(), c);
    }
  }
  return text;
}

struct SourcedCell {
  std::string src, pointer, text;
};

// The cells that name the JSON value they show (tools/html_report.h).
inline std::vector<SourcedCell> SourcedCells(const std::string& html) {
  static const std::regex cell("<td data-src=\"([^\"]*)\" data-ptr=\"([^\"]*)\"[^>]*>([^<]*)</td>");
  std::vector<SourcedCell> cells;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), cell); it != std::sregex_iterator();
       ++it) {
    cells.push_back({Unescape((*it)[1]), Unescape((*it)[2]), Unescape((*it)[3])});
  }
  return cells;
}

// Each cell's text is its JSON value (in `dir`/src): numbers to the 6 digits shown.
inline void ExpectCellsHoldTheJson(const std::vector<SourcedCell>& cells,
                                   const std::filesystem::path& dir) {
  std::map<std::string, nlohmann::json> files;
  for (const SourcedCell& cell : cells) {
    if (files.count(cell.src) == 0) files[cell.src] = ReadJson(dir / cell.src);
    const nlohmann::json::json_pointer pointer(cell.pointer);
    ASSERT_TRUE(files[cell.src].contains(pointer)) << cell.src << " " << cell.pointer;
    const nlohmann::json& value = files[cell.src].at(pointer);
    const std::string where = cell.src + " " + cell.pointer + ": " + cell.text;
    if (value.is_number_float()) {
      const double expected = value.get<double>();
      EXPECT_NEAR(std::stod(cell.text), expected, 1e-5 * std::abs(expected) + 1e-300) << where;
    } else if (value.is_string()) {
      EXPECT_EQ(cell.text, value.get<std::string>()) << where;
    } else if (value.is_null()) {
      EXPECT_EQ(cell.text, "-") << where;
    } else {
      EXPECT_EQ(cell.text, value.dump()) << where;
    }
  }
}

}  // namespace perch::test
