#pragma once
// Runs a program as a child process, its output to a log file, and measures it: what
// `perch study` uses to run cells in isolation (a crashing cell never takes the study down).

#include <filesystem>
#include <string>
#include <vector>

namespace perch::tools {

struct ProcessResult {
  int exit_code = -1;  // -1 when killed by a signal
  int signal = 0;      // the signal that ended it, else 0
  double wall_s = 0.0;
  double max_rss_mb = 0.0;  // peak resident memory of the child
};

// Runs argv[0] (a path) with the arguments, stdout and stderr appended to `log_path`, and
// waits. Throws core::OutputError when the log cannot be opened or the child not started.
ProcessResult RunProcess(const std::vector<std::string>& argv,
                         const std::filesystem::path& log_path);

// The program `name` found in $PATH; throws core::InputError when it is not there.
std::filesystem::path FindProgram(const std::string& name);

// This perch executable: $PERCH_EXECUTABLE when set (tests point it at the built binary),
// else /proc/self/exe.
std::filesystem::path PerchExecutable();

}  // namespace perch::tools
