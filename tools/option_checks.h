#pragma once
// Checks of command-line numbers and the shared --set option of every subcommand that takes
// a config. CLI11's Range and
// PositiveNumber let NaN through (every comparison with NaN is false), and CLI11 reads
// "-1" into an unsigned option as 2^64 - 1, so options use these instead.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace perch::tools {

// A finite number in [min, max].
CLI::Validator FiniteRange(double min, double max);
// A finite number in (0, max].
CLI::Validator PositiveFinite(double max);
// A whole number in [0, max] written in decimal digits (no sign, no leading zero: CLI11
// would read "010" as octal 8).
CLI::Validator Count(uint64_t max);

// `--set key.path=value` (repeatable): config overrides applied after the file, in order
// (core/config.h).
void AddSetOption(CLI::App* command, std::vector<std::string>* assignments);

}  // namespace perch::tools
