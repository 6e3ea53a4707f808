#include "core/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/input_file.h"

namespace perch::core {
namespace {

// The prefix of the layers made from --set assignments, whose positions mean nothing.
constexpr const char* kSetSource = "--set ";

std::string Position(const std::string& source, const YAML::Mark& mark) {
  if (mark.is_null() || source.rfind(kSetSource, 0) == 0) return source;
  return source + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

const char* NodeKind(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Null:
      return "nothing";
    default:
      return "a scalar";
  }
}

// Parses a scalar as T, accepting only a full, exact representation.
template <class T>
bool ParseScalar(const std::string& text, T* value) {
  if constexpr (std::is_same_v<T, bool>) {
    static const std::map<std::string, bool> kBools = {
        {"true", true},   {"True", true},   {"TRUE", true},   {"yes", true}, {"on", true},
        {"false", false}, {"False", false}, {"FALSE", false}, {"no", false}, {"off", false}};
    const auto it = kBools.find(text);
    if (it == kBools.end()) return false;
    *value = it->second;
    return true;
  } else if constexpr (std::is_same_v<T, std::string>) {
    *value = text;
    return true;
  } else {
    std::string_view s(text);
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *value);
    if (ec != std::errc() || end != s.data() + s.size()) return false;
    if constexpr (std::is_floating_point_v<T>) return std::isfinite(*value);
    return true;
  }
}

template <class T>
const char* TypeName() {
  if constexpr (std::is_same_v<T, bool>)
    return "true or false";
  else if constexpr (std::is_same_v<T, std::string>)
    return "a string";
  else if constexpr (std::is_floating_point_v<T>)
    return "a finite number";
  else
    return "an integer";
}

}  // namespace

struct ConfigReader::State {
  struct Frame {
    YAML::Node node;
    std::string prefix;
    std::set<std::string> visited;
  };
  std::string source;
  std::vector<Frame> frames;
  std::map<std::string, YAML::Mark> marks;  // key path -> position of its value

  std::string Path(const char* key) const { return frames.back().prefix + key; }

  [[noreturn]] void Fail(const YAML::Mark& mark, const std::string& path,
                         const std::string& message) const {
    throw ConfigError(Position(source, mark) + ": " + path + ": " + message);
  }

  // The value node of `key` in the current mapping, or a null node when absent.
  YAML::Node Find(const char* key) {
    Frame& frame = frames.back();
    frame.visited.insert(key);
    if (!frame.node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    for (auto it = frame.node.begin(); it != frame.node.end(); ++it) {
      if (it->first.Scalar() == key) {
        marks[Path(key)] = it->second.Mark();
        return it->second;
      }
    }
    return YAML::Node(YAML::NodeType::Undefined);
  }

  template <class T>
  void ReadScalar(const char* key, T* value) {
    const YAML::Node node = Find(key);
    if (!node.IsDefined()) return;
    if (!node.IsScalar()) {
      Fail(node.Mark(), Path(key),
           std::string("expected ") + TypeName<T>() + ", got " + NodeKind(node));
    }
    if (!ParseScalar(node.Scalar(), value)) {
      Fail(node.Mark(), Path(key),
           std::string("expected ") + TypeName<T>() + ", got '" + node.Scalar() + "'");
    }
  }

  template <class T>
  void ReadList(const char* key, std::vector<T>* values) {
    const YAML::Node node = Find(key);
    if (!node.IsDefined()) return;
    if (!node.IsSequence()) {
      Fail(node.Mark(), Path(key), std::string("expected a list, got ") + NodeKind(node));
    }
    std::vector<T> parsed;
    for (size_t i = 0; i < node.size(); ++i) {
      const YAML::Node item = node[i];
      T value{};
      if (!item.IsScalar() || !ParseScalar(item.Scalar(), &value)) {
        Fail(item.Mark(), Path(key) + "[" + std::to_string(i) + "]",
             std::string("expected ") + TypeName<T>() + ", got " +
                 (item.IsScalar() ? "'" + item.Scalar() + "'" : NodeKind(item)));
      }
      parsed.push_back(value);
    }
    *values = std::move(parsed);
  }

  void CheckUnknownKeys() const {
    const Frame& frame = frames.back();
    if (!frame.node.IsMap()) return;
    for (auto it = frame.node.begin(); it != frame.node.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (frame.visited.count(key) > 0) continue;
      std::string best;
      size_t best_distance = std::string::npos;
      for (const std::string& candidate : frame.visited) {
        const size_t d = EditDistance(key, candidate);
        if (d < best_distance) best_distance = d, best = candidate;
      }
      std::string hint;
      if (!best.empty() && best_distance <= std::max<size_t>(2, key.size() / 3)) {
        hint = " (did you mean '" + best + "'?)";
      } else {
        std::string all;
        for (const std::string& candidate : frame.visited)
          all += (all.empty() ? "" : ", ") + candidate;
        hint = " (valid keys: " + all + ")";
      }
      Fail(it->first.Mark(), frame.prefix + key, "unknown key" + hint);
    }
  }
};

ConfigReader::ConfigReader(const std::string& yaml_text, std::string source_name)
    : state_(std::make_unique<State>()) {
  state_->source = std::move(source_name);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(Position(state_->source, e.mark) + ": invalid YAML: " + e.msg);
  }
  if (!root.IsMap() && !root.IsNull()) {
    throw ConfigError(Position(state_->source, root.Mark()) +
                      ": expected a mapping of keys at the top level, got " + NodeKind(root));
  }
  state_->frames.push_back({root, "", {}});
}

ConfigReader::~ConfigReader() = default;

void ConfigReader::operator()(const char* key, bool& value) { state_->ReadScalar(key, &value); }
void ConfigReader::operator()(const char* key, int& value) { state_->ReadScalar(key, &value); }
void ConfigReader::operator()(const char* key, int64_t& value) { state_->ReadScalar(key, &value); }
void ConfigReader::operator()(const char* key, double& value) { state_->ReadScalar(key, &value); }
void ConfigReader::operator()(const char* key, std::string& value) {
  state_->ReadScalar(key, &value);
}
void ConfigReader::operator()(const char* key, std::vector<double>& value) {
  state_->ReadList(key, &value);
}
void ConfigReader::operator()(const char* key, std::vector<int>& value) {
  state_->ReadList(key, &value);
}
void ConfigReader::operator()(const char* key, std::vector<std::string>& value) {
  state_->ReadList(key, &value);
}

bool ConfigReader::EnterSection(const char* key) {
  const YAML::Node node = state_->Find(key);
  if (!node.IsDefined() || node.IsNull()) return false;
  if (!node.IsMap()) {
    state_->Fail(node.Mark(), state_->Path(key),
                 std::string("expected a mapping, got ") + NodeKind(node));
  }
  state_->frames.push_back({node, state_->Path(key) + ".", {}});
  return true;
}

std::optional<size_t> ConfigReader::EnterList(const char* key) {
  const YAML::Node node = state_->Find(key);
  if (!node.IsDefined() || node.IsNull()) return std::nullopt;
  if (!node.IsSequence()) {
    state_->Fail(node.Mark(), state_->Path(key),
                 std::string("expected a list, got ") + NodeKind(node));
  }
  return node.size();
}

void ConfigReader::EnterListItem(const char* key, size_t index) {
  const YAML::Node map = state_->frames.back().node;  // const: operator[] inserts nothing
  const YAML::Node item = map[key][index];
  const std::string path = state_->Path(key) + "[" + std::to_string(index) + "]";
  if (!item.IsMap()) {
    state_->Fail(item.Mark(), path, std::string("expected a mapping, got ") + NodeKind(item));
  }
  state_->marks[path] = item.Mark();
  state_->frames.push_back({item, path + ".", {}});
}

void ConfigReader::LeaveSection() {
  state_->CheckUnknownKeys();
  state_->frames.pop_back();
}

void ConfigReader::FinishRoot() {
  state_->frames.back().visited.insert("extends");  // resolved by ConfigLayers
  state_->CheckUnknownKeys();
}

bool ConfigReader::ReadChoiceName(const char* key, const std::vector<std::string>& names,
                                  std::string* name) {
  const YAML::Node node = state_->Find(key);
  if (!node.IsDefined()) return false;
  std::string all;
  for (const std::string& candidate : names) all += (all.empty() ? "" : ", ") + candidate;
  if (!node.IsScalar() || std::find(names.begin(), names.end(), node.Scalar()) == names.end()) {
    state_->Fail(node.Mark(), state_->Path(key),
                 "expected one of " + all + ", got " +
                     (node.IsScalar() ? "'" + node.Scalar() + "'" : std::string(NodeKind(node))));
  }
  *name = node.Scalar();
  return true;
}

void ConfigReader::ThrowValidationError(const ConfigValueError& error) const {
  const auto it = state_->marks.find(error.key());
  const YAML::Mark mark = it == state_->marks.end() ? YAML::Mark::null_mark() : it->second;
  state_->Fail(mark, error.key(), error.what());
}

struct ConfigWriter::State {
  YAML::Emitter out;
};

ConfigWriter::ConfigWriter() : state_(std::make_unique<State>()) {
  state_->out.SetDoublePrecision(17);
  state_->out << YAML::BeginMap;
}
ConfigWriter::~ConfigWriter() = default;

namespace {
// Shortest text that reads back to the same double.
std::string DoubleText(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  std::string text(buffer, result.ptr);
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}
}  // namespace

void ConfigWriter::operator()(const char* key, const bool& value) {
  state_->out << YAML::Key << key << YAML::Value << (value ? "true" : "false");
}
void ConfigWriter::operator()(const char* key, const int& value) {
  state_->out << YAML::Key << key << YAML::Value << value;
}
void ConfigWriter::operator()(const char* key, const int64_t& value) {
  state_->out << YAML::Key << key << YAML::Value << value;
}
void ConfigWriter::operator()(const char* key, const double& value) {
  state_->out << YAML::Key << key << YAML::Value << DoubleText(value);
}
void ConfigWriter::operator()(const char* key, const std::string& value) {
  state_->out << YAML::Key << key << YAML::Value << YAML::DoubleQuoted << value;
}
void ConfigWriter::operator()(const char* key, const std::vector<double>& value) {
  state_->out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double v : value) state_->out << DoubleText(v);
  state_->out << YAML::EndSeq;
}
void ConfigWriter::operator()(const char* key, const std::vector<int>& value) {
  state_->out << YAML::Key << key << YAML::Value << YAML::Flow << value;
}
void ConfigWriter::operator()(const char* key, const std::vector<std::string>& value) {
  state_->out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const std::string& v : value) state_->out << YAML::DoubleQuoted << v;
  state_->out << YAML::EndSeq;
}

void ConfigWriter::BeginSection(const char* key) {
  state_->out << YAML::Key << key << YAML::Value << YAML::BeginMap;
}
void ConfigWriter::EndSection() { state_->out << YAML::EndMap; }
void ConfigWriter::BeginList(const char* key) {
  state_->out << YAML::Key << key << YAML::Value << YAML::BeginSeq;
}
void ConfigWriter::BeginListItem() { state_->out << YAML::BeginMap; }
void ConfigWriter::EndList() { state_->out << YAML::EndSeq; }

std::string ConfigWriter::Finish() {
  state_->out << YAML::EndMap;
  return std::string(state_->out.c_str()) + "\n";
}

std::string ReadTextFile(const std::filesystem::path& path) {
  std::ifstream in = OpenInputFile(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError("cannot read " + path.string());
  return text.str();
}

namespace {

// The `extends` path of a config text, relative to `path`; empty when it has none.
std::filesystem::path ExtendsPath(const std::string& text, const std::filesystem::path& path) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(Position(path.string(), e.mark) + ": invalid YAML: " + e.msg);
  }
  if (!root.IsMap() || !root["extends"]) return {};
  const YAML::Node extends = root["extends"];
  if (!extends.IsScalar() || extends.Scalar().empty()) {
    throw ConfigError(Position(path.string(), extends.Mark()) +
                      ": extends: expected the path of a config file");
  }
  return path.parent_path() / extends.Scalar();
}

}  // namespace

// `a.b.c=value` as the YAML of that one key.
ConfigLayer ConfigAssignmentLayer(const std::string& assignment) {
  const std::string source = kSetSource + assignment;
  const size_t equals = assignment.find('=');
  const std::string key_path = assignment.substr(0, equals);
  const auto bad = [&](const std::string& why) {
    return ConfigError(source + ": expected key.path=value (" + why + ")");
  };
  if (equals == std::string::npos) throw bad("no '='");
  std::vector<std::string> keys;
  std::stringstream keys_in(key_path);
  for (std::string key; std::getline(keys_in, key, '.');) {
    if (key.empty() ||
        key.find_first_not_of("abcdefghijklmnopqrstuvwxyz"
                              "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") != std::string::npos) {
      throw bad("bad key '" + key + "'");
    }
    keys.push_back(key);
  }
  if (keys.empty() || key_path.back() == '.') throw bad("no key");
  std::string text;
  for (size_t i = 0; i < keys.size(); ++i) {
    text += std::string(2 * i, ' ') + keys[i] + ":" + (i + 1 < keys.size() ? "\n" : " ");
  }
  return {text + assignment.substr(equals + 1) + "\n", source};
}

std::vector<ConfigLayer> ConfigLayers(const std::filesystem::path& path) {
  std::vector<ConfigLayer> layers;
  std::vector<std::filesystem::path> chain;
  for (std::filesystem::path file = path; !file.empty();) {
    const std::filesystem::path normal = std::filesystem::weakly_canonical(file);
    if (std::find(chain.begin(), chain.end(), normal) != chain.end()) {
      throw ConfigError(chain.back().string() + ": extends: " + file.string() +
                        " extends itself through the chain");
    }
    if (!chain.empty() && !std::filesystem::exists(file)) {
      throw ConfigError(chain.back().string() + ": extends: " + file.string() + " not found");
    }
    chain.push_back(normal);
    std::string text = ReadTextFile(file);
    const std::filesystem::path base = ExtendsPath(text, file);
    layers.insert(layers.begin(), {std::move(text), file.string()});
    file = base;
  }
  return layers;
}

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace perch::core
