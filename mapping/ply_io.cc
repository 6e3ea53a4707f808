#include "mapping/ply_io.h"

#include <glog/logging.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/input_file.h"

namespace perch::mapping {
namespace {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyProperty {
  std::string name;
  int size = 0;  // bytes of the value (or of each list item)
  std::string type;
  bool is_list = false;
  int count_size = 0;  // bytes of a list's count
  std::string count_type;
};

struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProperty> properties;
};

int TypeSize(const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "int32" || type == "uint32" || type == "float" ||
      type == "float32") {
    return 4;
  }
  if (type == "double" || type == "float64") return 8;
  return 0;
}

bool IsLittleEndianHost() {
  const uint16_t one = 1;
  uint8_t first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

// A binary value of PLY type `type` at `bytes` as double.
double DecodeBinary(const char* bytes, const std::string& type, int size, bool swap) {
  char buffer[8];
  for (int i = 0; i < size; ++i) buffer[i] = bytes[swap ? size - 1 - i : i];
  auto as = [&buffer](auto value) {
    std::memcpy(&value, buffer, sizeof(value));
    return static_cast<double>(value);
  };
  if (type == "char" || type == "int8") return as(int8_t{});
  if (type == "uchar" || type == "uint8") return as(uint8_t{});
  if (type == "short" || type == "int16") return as(int16_t{});
  if (type == "ushort" || type == "uint16") return as(uint16_t{});
  if (type == "int" || type == "int32") return as(int32_t{});
  if (type == "uint" || type == "uint32") return as(uint32_t{});
  if (type == "float" || type == "float32") return as(float{});
  return as(double{});
}

class PlyReader {
 public:
  explicit PlyReader(const std::filesystem::path& path)
      : path_(path), in_(core::OpenInputFile(path, std::ios::binary)) {
    ReadHeader();
  }

  PointCloud Read(std::vector<Rgb>* colors) {
    PointCloud cloud;
    std::vector<Rgb> rgb;
    bool vertices_seen = false;
    for (const PlyElement& element : elements_) {
      if (element.name != "vertex") {
        SkipElement(element);
        continue;
      }
      vertices_seen = true;
      ReadVertices(element, &cloud, &rgb);
      break;
    }
    if (!vertices_seen) Fail("no 'vertex' element");
    if (colors != nullptr) *colors = std::move(rgb);
    return cloud;
  }

 private:
  [[noreturn]] void Fail(const std::string& message) const {
    throw core::InputError(path_.string() + ": " + message);
  }

  void ReadHeader() {
    std::string line;
    if (!std::getline(in_, line) || line.substr(0, 3) != "ply") Fail("not a PLY file");
    bool have_format = false;
    while (std::getline(in_, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      std::istringstream words(line);
      std::string keyword;
      words >> keyword;
      if (keyword == "end_header") {
        if (!have_format) Fail("the header has no 'format' line");
        return;
      }
      if (keyword == "format") {
        std::string format;
        words >> format;
        if (format == "ascii") {
          format_ = PlyFormat::kAscii;
        } else if (format == "binary_little_endian") {
          format_ = PlyFormat::kBinaryLittleEndian;
        } else if (format == "binary_big_endian") {
          format_ = PlyFormat::kBinaryBigEndian;
        } else {
          Fail("unknown format '" + format + "'");
        }
        have_format = true;
      } else if (keyword == "element") {
        PlyElement element;
        long long count = -1;
        words >> element.name >> count;
        if (!words || count < 0) Fail("bad element line '" + line + "'");
        element.count = static_cast<size_t>(count);
        elements_.push_back(element);
      } else if (keyword == "property") {
        if (elements_.empty()) Fail("property before any element: '" + line + "'");
        PlyProperty property;
        words >> property.type;
        if (property.type == "list") {
          property.is_list = true;
          words >> property.count_type >> property.type;
          property.count_size = TypeSize(property.count_type);
          if (property.count_size == 0) Fail("unknown list count type in '" + line + "'");
        }
        words >> property.name;
        property.size = TypeSize(property.type);
        if (!words || property.size == 0) Fail("bad property line '" + line + "'");
        elements_.back().properties.push_back(property);
      } else if (keyword != "comment" && keyword != "obj_info" && !keyword.empty()) {
        Fail("unexpected header line '" + line + "'");
      }
    }
    Fail("the header has no 'end_header'");
  }

  bool Swap() const { return (format_ == PlyFormat::kBinaryLittleEndian) != IsLittleEndianHost(); }

  // One item of `element`: every scalar property's value (lists are skipped).
  void ReadItem(const PlyElement& element, std::vector<double>* values) {
    values->clear();
    if (format_ == PlyFormat::kAscii) {
      std::string line;
      if (!std::getline(in_, line)) Fail("the file ends inside element '" + element.name + "'");
      std::istringstream words(line);
      for (const PlyProperty& property : element.properties) {
        double value;
        if (!(words >> value)) Fail("bad " + element.name + " line '" + line + "'");
        if (property.is_list) {
          for (long long i = 0; i < static_cast<long long>(value); ++i) {
            double item;
            if (!(words >> item)) Fail("bad list in " + element.name + " line '" + line + "'");
          }
          values->push_back(0.0);
        } else {
          values->push_back(value);
        }
      }
      return;
    }
    char buffer[8];
    for (const PlyProperty& property : element.properties) {
      if (property.is_list) {
        if (!in_.read(buffer, property.count_size)) Truncated(element);
        const double count = DecodeBinary(buffer, property.count_type, property.count_size, Swap());
        if (count < 0) Fail("negative list length in element '" + element.name + "'");
        in_.ignore(static_cast<std::streamsize>(count) * property.size);
        values->push_back(0.0);
        continue;
      }
      if (!in_.read(buffer, property.size)) Truncated(element);
      values->push_back(DecodeBinary(buffer, property.type, property.size, Swap()));
    }
  }

  [[noreturn]] void Truncated(const PlyElement& element) const {
    Fail("the file ends inside element '" + element.name + "' (expected " +
         std::to_string(element.count) + " items)");
  }

  void SkipElement(const PlyElement& element) {
    std::vector<double> values;
    for (size_t i = 0; i < element.count; ++i) ReadItem(element, &values);
  }

  int PropertyIndex(const PlyElement& element, const std::string& name) const {
    for (size_t i = 0; i < element.properties.size(); ++i) {
      if (element.properties[i].name == name && !element.properties[i].is_list) {
        return static_cast<int>(i);
      }
    }
    return -1;
  }

  void ReadVertices(const PlyElement& element, PointCloud* cloud, std::vector<Rgb>* colors) {
    const int x = PropertyIndex(element, "x");
    const int y = PropertyIndex(element, "y");
    const int z = PropertyIndex(element, "z");
    if (x < 0 || y < 0 || z < 0) Fail("the vertex element lacks x, y or z");
    const int r = PropertyIndex(element, "red");
    const int g = PropertyIndex(element, "green");
    const int b = PropertyIndex(element, "blue");
    const bool has_color = r >= 0 && g >= 0 && b >= 0;
    cloud->reserve(element.count);
    std::vector<double> values;
    for (size_t i = 0; i < element.count; ++i) {
      ReadItem(element, &values);
      cloud->emplace_back(values[x], values[y], values[z]);
      if (has_color) {
        colors->push_back({static_cast<uint8_t>(values[r]), static_cast<uint8_t>(values[g]),
                           static_cast<uint8_t>(values[b])});
      }
    }
  }

  std::filesystem::path path_;
  std::ifstream in_;
  PlyFormat format_ = PlyFormat::kAscii;
  std::vector<PlyElement> elements_;
};

void AppendLittleEndian(float value, std::string* out) {
  char bytes[4];
  std::memcpy(bytes, &value, 4);
  if (!IsLittleEndianHost()) std::swap(bytes[0], bytes[3]), std::swap(bytes[1], bytes[2]);
  out->append(bytes, 4);
}

}  // namespace

void WritePly(const std::filesystem::path& path, const PointCloud& cloud,
              const std::vector<Rgb>* colors) {
  CHECK(colors == nullptr || colors->size() == cloud.size())
      << "WritePly: " << colors->size() << " colors for " << cloud.size() << " points";
  std::string data = "ply\nformat binary_little_endian 1.0\ncomment perch\nelement vertex " +
                     std::to_string(cloud.size()) +
                     "\nproperty float x\nproperty float y\nproperty float z\n";
  if (colors != nullptr) data += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  data += "end_header\n";
  data.reserve(data.size() + cloud.size() * (colors != nullptr ? 15 : 12));
  for (size_t i = 0; i < cloud.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) AppendLittleEndian(cloud[i][axis], &data);
    if (colors != nullptr) data.append(reinterpret_cast<const char*>((*colors)[i].data()), 3);
  }
  core::WriteFileAtomic(path, data);
}

PointCloud ReadPly(const std::filesystem::path& path, std::vector<Rgb>* colors) {
  if (colors != nullptr) colors->clear();
  return PlyReader(path).Read(colors);
}

}  // namespace perch::mapping
