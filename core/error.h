#pragma once
// Errors that stop a command: bad files, bad config, unusable input. Library code throws
// these and never exits; tools/ catches them, prints what() and returns an exit code.
// Programmer mistakes are CHECKs instead, and bad sensor rows are counted, not thrown.

#include <stdexcept>
#include <string>

namespace perch::core {

// A file or its content cannot be used (missing, unreadable, malformed).
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A config file or value is invalid; what() is "file:line:column: key.path: message".
class ConfigError : public InputError {
 public:
  using InputError::InputError;
};

// The input is readable but the requested computation is not defined on it
// (e.g. fewer than 3 matched poses for an alignment).
class DegenerateInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Writing an output failed (disk full, permissions).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace perch::core
