#pragma once
// Config loading: YAML files map onto plain `XxxConfig` structs.
//
// A config struct lists its keys once, in a `Visit` member template that both the reader
// and the writer use, and checks its values in `Validate()`:
//
//   struct WindowConfig {
//     int size = 10;
//     double huber_sigmas = 2.0;
//     SolverConfig solver;                       // nested struct: a YAML mapping
//     template <class V> void Visit(V& v) {
//       v("size", size);
//       v("huber_sigmas", huber_sigmas);
//       v("solver", solver);
//     }
//     void Validate() const {
//       RequireConfig(size >= 2, "size", "must be at least 2 (got " + std::to_string(size) + ")");
//       ValidateSection("solver", solver);
//     }
//   };
//
// Keys absent from the file keep their defaults. Unknown keys are errors that suggest the
// nearest valid key; wrong types and failed Validate() checks are errors of the form
// `file:line:column: key.path: message`. ConfigToYaml writes the effective config back.
//
// Overlays: a file may start from another with a top-level `extends: PATH` (relative to the
// file; chains allowed, cycles are errors) and override keys; `--set key.path=value`
// assignments (the value in YAML: 0.5, true, [1, 2], "text") apply on top, in order. Each
// layer is validated when applied, so a base file must be valid on its own.

#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/error.h"

namespace perch::core {

// Thrown by Validate(); `key` is relative to the struct being validated.
class ConfigValueError : public std::runtime_error {
 public:
  ConfigValueError(std::string key, const std::string& message)
      : std::runtime_error(message), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

inline void RequireConfig(bool ok, const std::string& key, const std::string& message) {
  if (!ok) throw ConfigValueError(key, message);
}

// Validates a nested config, prefixing its keys with `key.`.
template <class Config>
void ValidateSection(const std::string& key, const Config& section) {
  try {
    section.Validate();
  } catch (const ConfigValueError& e) {
    throw ConfigValueError(key + "." + e.key(), e.what());
  }
}

namespace internal {
template <class T, class = void>
struct IsConfigSection : std::false_type {};
template <class T>
struct IsConfigSection<T, std::void_t<decltype(std::declval<T&>().Validate())>> : std::true_type {};
}  // namespace internal

// Reads a parsed YAML document into config structs (see Visit above).
class ConfigReader {
 public:
  ConfigReader(const std::string& yaml_text, std::string source_name);
  ~ConfigReader();

  void operator()(const char* key, bool& value);
  void operator()(const char* key, int& value);
  void operator()(const char* key, int64_t& value);
  void operator()(const char* key, double& value);
  void operator()(const char* key, std::string& value);
  void operator()(const char* key, std::vector<double>& value);
  void operator()(const char* key, std::vector<int>& value);
  void operator()(const char* key, std::vector<std::string>& value);

  template <class Config, std::enable_if_t<internal::IsConfigSection<Config>::value, int> = 0>
  void operator()(const char* key, Config& section) {
    if (!EnterSection(key)) return;
    section.Visit(*this);
    LeaveSection();
  }

  // A list of mappings; a layer that sets it replaces the whole list.
  template <class Config, std::enable_if_t<internal::IsConfigSection<Config>::value, int> = 0>
  void operator()(const char* key, std::vector<Config>& sections) {
    const std::optional<size_t> n = EnterList(key);
    if (!n) return;
    std::vector<Config> parsed(*n);
    for (size_t i = 0; i < *n; ++i) {
      EnterListItem(key, i);
      parsed[i].Visit(*this);
      LeaveSection();
    }
    sections = std::move(parsed);
  }

  // An enum field stored as one of the given names.
  template <class Enum>
  void Choice(const char* key, Enum& value,
              const std::vector<std::pair<const char*, Enum>>& names) {
    std::string name;
    if (!ReadChoiceName(key, ChoiceNames(names), &name)) return;
    for (const auto& [candidate, enum_value] : names) {
      if (name == candidate) value = enum_value;
    }
  }

  // Reads the top level; throws ConfigError on unknown keys.
  template <class Config>
  void ReadRoot(Config& config) {
    config.Visit(*this);
    FinishRoot();
  }
  // Rethrows a Validate() failure with the file position of the offending key.
  [[noreturn]] void ThrowValidationError(const ConfigValueError& error) const;

 private:
  struct State;
  template <class Enum>
  static std::vector<std::string> ChoiceNames(
      const std::vector<std::pair<const char*, Enum>>& names) {
    std::vector<std::string> out;
    for (const auto& entry : names) out.emplace_back(entry.first);
    return out;
  }
  bool EnterSection(const char* key);
  // The length of the list at `key` (nullopt when absent); then each item in turn.
  std::optional<size_t> EnterList(const char* key);
  void EnterListItem(const char* key, size_t index);
  void LeaveSection();
  void FinishRoot();
  bool ReadChoiceName(const char* key, const std::vector<std::string>& names, std::string* name);

  std::unique_ptr<State> state_;
};

// Writes config structs as YAML (the effective config of a run).
class ConfigWriter {
 public:
  ConfigWriter();
  ~ConfigWriter();

  void operator()(const char* key, const bool& value);
  void operator()(const char* key, const int& value);
  void operator()(const char* key, const int64_t& value);
  void operator()(const char* key, const double& value);
  void operator()(const char* key, const std::string& value);
  void operator()(const char* key, const std::vector<double>& value);
  void operator()(const char* key, const std::vector<int>& value);
  void operator()(const char* key, const std::vector<std::string>& value);

  template <class Config, std::enable_if_t<internal::IsConfigSection<Config>::value, int> = 0>
  void operator()(const char* key, const Config& section) {
    BeginSection(key);
    const_cast<Config&>(section).Visit(*this);
    EndSection();
  }

  template <class Config, std::enable_if_t<internal::IsConfigSection<Config>::value, int> = 0>
  void operator()(const char* key, const std::vector<Config>& sections) {
    BeginList(key);
    for (const Config& section : sections) {
      BeginListItem();
      const_cast<Config&>(section).Visit(*this);
      EndSection();
    }
    EndList();
  }

  template <class Enum>
  void Choice(const char* key, const Enum& value,
              const std::vector<std::pair<const char*, Enum>>& names) {
    for (const auto& [name, enum_value] : names) {
      if (value == enum_value) (*this)(key, std::string(name));
    }
  }

  // Closes the document and returns the YAML text; call once, last.
  std::string Finish();

 private:
  struct State;
  void BeginSection(const char* key);
  void EndSection();
  void BeginList(const char* key);
  void BeginListItem();
  void EndList();

  std::unique_ptr<State> state_;
};

// Applies the YAML in `yaml_text` on top of `config` (keys absent keep their values), then
// validates. `source_name` is used in messages. Throws ConfigError.
template <class Config>
void ApplyConfigYaml(const std::string& yaml_text, const std::string& source_name, Config* config) {
  ConfigReader reader(yaml_text, source_name);
  reader.ReadRoot(*config);
  try {
    config->Validate();
  } catch (const ConfigValueError& e) {
    reader.ThrowValidationError(e);
  }
}

// Reads a file's whole text; throws InputError when it cannot be read.
std::string ReadTextFile(const std::filesystem::path& path);

// One YAML text of a config and the name its messages use.
struct ConfigLayer {
  std::string text;
  std::string source;
};

// The file's `extends` chain, base first, ending with the file itself. Throws ConfigError
// (bad extends, cycle) and InputError (unreadable file).
std::vector<ConfigLayer> ConfigLayers(const std::filesystem::path& path);
// A `--set key.path=value` assignment as a layer; throws ConfigError when malformed.
ConfigLayer ConfigAssignmentLayer(const std::string& assignment);

// Applies `--set` assignments in order on top of `config` (each validated).
template <class Config>
void ApplyConfigAssignments(const std::vector<std::string>& assignments, Config* config) {
  for (const std::string& assignment : assignments) {
    const ConfigLayer layer = ConfigAssignmentLayer(assignment);
    ApplyConfigYaml(layer.text, layer.source, config);
  }
}

template <class Config>
Config LoadConfigFile(const std::filesystem::path& path,
                      const std::vector<std::string>& assignments = {}) {
  Config config;
  for (const ConfigLayer& layer : ConfigLayers(path)) {
    ApplyConfigYaml(layer.text, layer.source, &config);
  }
  ApplyConfigAssignments(assignments, &config);
  return config;
}

// Loads only the section `key` of a file (e.g. `backend` of a pipeline config), for code
// that knows one section; unknown keys inside the section are errors, its siblings are not
// read. An absent section leaves the defaults.
template <class Config>
Config LoadConfigSection(const std::filesystem::path& path, const char* key) {
  Config config;
  for (const ConfigLayer& layer : ConfigLayers(path)) {
    ConfigReader reader(layer.text, layer.source);
    reader(key, config);
    try {
      ValidateSection(key, config);
    } catch (const ConfigValueError& e) {
      reader.ThrowValidationError(e);
    }
  }
  return config;
}

template <class Config>
std::string ConfigToYaml(const Config& config) {
  ConfigWriter writer;
  // Visit is one non-const template shared with the reader; the writer only reads fields.
  const_cast<Config&>(config).Visit(writer);
  return writer.Finish();
}

// Levenshtein distance, for "did you mean" suggestions.
size_t EditDistance(const std::string& a, const std::string& b);

}  // namespace perch::core
