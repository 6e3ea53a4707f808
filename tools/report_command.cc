// `perch report RUN_DIR [--out FILE]`: writes a self-contained HTML page of a `perch run`
// folder (tools/html_report.h), RUN_DIR/report.html unless --out says otherwise. The page
// inlines everything it shows, so it opens offline and can be mailed on its own.

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "core/atomic_file.h"
#include "tools/command.h"
#include "tools/html_report.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

struct ReportOptions {
  std::string run_dir;
  std::string out_path;  // empty: RUN_DIR/report.html
};

int RunReport(const ReportOptions& options) {
  const fs::path out = options.out_path.empty() ? fs::path(options.run_dir) / "report.html"
                                                : fs::path(options.out_path);
  RunReportStats stats;
  const std::string html = RunReportHtml(options.run_dir, &stats);
  core::WriteFileAtomic(out, html);
  std::cout << "report: " << out.string() << " (" << html.size() / 1024 << " KiB; 3D view of "
            << stats.shown_points << " of " << stats.map_points << " map points and "
            << stats.keyframes << " keyframes)\n";
  return kExitOk;
}

}  // namespace

void AddReportCommand(CLI::App& app, CommandRunner* run) {
  auto options = std::make_shared<ReportOptions>();
  CLI::App* command = app.add_subcommand(
      "report", "Write a self-contained HTML page (tables, plots, 3D map) of a perch run folder");
  command->add_option("RUN_DIR", options->run_dir, "run folder of perch run")->required();
  command->add_option("--out", options->out_path, "output file (default RUN_DIR/report.html)");
  command->callback([options, run] { *run = [options] { return RunReport(*options); }; });
}

}  // namespace perch::tools
