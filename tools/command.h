#pragma once
// Subcommand registration. Each subcommand file defines one Add...Command function that
// adds a CLI11 subcommand with its options and sets `run` when the subcommand is chosen.
// main.cc parses the command line and calls `run`, which returns an exit code.

#include <CLI/CLI.hpp>
#include <functional>
#include <ostream>

namespace perch::tools {

// Exit codes of the perch executable (documented in the README).
enum ExitCode : int {
  kExitOk = 0,
  kExitInternalError = 1,  // a bug or an unexpected exception
  kExitUsage = 2,          // bad command line
  kExitBadInput = 3,       // a dataset, trajectory or config file is missing or invalid
  kExitDegenerate = 4,     // the input is valid but the computation is undefined on it
  kExitOutputError = 5,    // an output could not be written
};

inline constexpr const char* kPerchVersion = "0.1.0";

using CommandRunner = std::function<int()>;

// Runs a chosen subcommand, printing an error and mapping exceptions to exit codes.
int RunCommand(const CommandRunner& run, std::ostream& err);

void AddInfoCommand(CLI::App& app, CommandRunner* run);
void AddEvalCommand(CLI::App& app, CommandRunner* run);
void AddSimulateCommand(CLI::App& app, CommandRunner* run);
void AddRunCommand(CLI::App& app, CommandRunner* run);
void AddLandingCommand(CLI::App& app, CommandRunner* run);
void AddSmoothCommand(CLI::App& app, CommandRunner* run);
void AddStudyCommand(CLI::App& app, CommandRunner* run);
void AddReportCommand(CLI::App& app, CommandRunner* run);

}  // namespace perch::tools
