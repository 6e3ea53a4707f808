// perch: command-line entry point. Parses the subcommand and maps errors to exit codes.

#include <glog/logging.h>

#include <iostream>
#include <string>

#include "tools/command.h"

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  using namespace perch::tools;

  CLI::App app{"perch: factor-graph SLAM backend and landing-zone mapper for small UAVs"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("perch ") + kPerchVersion);
  CommandRunner run;
  AddInfoCommand(app, &run);
  AddEvalCommand(app, &run);
  AddSimulateCommand(app, &run);
  AddRunCommand(app, &run);
  AddLandingCommand(app, &run);
  AddSmoothCommand(app, &run);
  AddStudyCommand(app, &run);
  AddReportCommand(app, &run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  return RunCommand(run, std::cerr);
}
