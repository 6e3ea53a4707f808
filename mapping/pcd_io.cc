// PCD reading (declared in ply_io.h). Written here rather than taken from PCL, whose reader
// crashes on some malformed files; bad input must end in an InputError.

#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/input_file.h"
#include "mapping/ply_io.h"

namespace perch::mapping {
namespace {

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  int offset = 0;  // bytes into a binary point
  int column = 0;  // first value's index in an ascii line
};

double Decode(const char* bytes, const PcdField& field) {
  const auto as = [bytes](auto value) {
    std::memcpy(&value, bytes, sizeof(value));
    return static_cast<double>(value);
  };
  if (field.type == 'F') return field.size == 8 ? as(double{}) : as(float{});
  if (field.type == 'I') {
    switch (field.size) {
      case 1:
        return as(int8_t{});
      case 2:
        return as(int16_t{});
      case 4:
        return as(int32_t{});
      default:
        return as(int64_t{});
    }
  }
  switch (field.size) {
    case 1:
      return as(uint8_t{});
    case 2:
      return as(uint16_t{});
    case 4:
      return as(uint32_t{});
    default:
      return as(uint64_t{});
  }
}

}  // namespace

PointCloud ReadPcd(const std::filesystem::path& path) {
  const auto fail = [&path](const std::string& message) -> void {
    throw core::InputError(path.string() + ": " + message);
  };
  std::ifstream in = core::OpenInputFile(path, std::ios::binary);
  std::vector<PcdField> fields;
  long long points = -1;
  std::string data;
  std::string line;
  while (data.empty() && std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key.empty() || key[0] == '#') continue;
    std::vector<std::string> values;
    for (std::string value; words >> value;) values.push_back(value);
    if (key == "FIELDS") {
      fields.clear();
      for (const std::string& name : values) fields.push_back({name});
    } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      if (values.size() != fields.size()) fail(key + " does not list one value per field");
      for (size_t i = 0; i < fields.size(); ++i) {
        if (key == "TYPE") {
          fields[i].type = values[i].empty() ? '?' : values[i][0];
        } else {
          (key == "SIZE" ? fields[i].size : fields[i].count) = std::atoi(values[i].c_str());
        }
      }
    } else if (key == "POINTS") {
      points = values.empty() ? -1 : std::atoll(values[0].c_str());
    } else if (key == "DATA") {
      data = values.empty() ? "?" : values[0];
    } else if (key != "VERSION" && key != "WIDTH" && key != "HEIGHT" && key != "VIEWPOINT") {
      fail("not a PCD file (unexpected header line '" + line + "')");
    }
  }
  if (data.empty() || fields.empty() || points < 0) {
    fail("not a PCD file (needs FIELDS, POINTS and DATA)");
  }
  int point_size = 0, columns = 0;
  const PcdField* xyz[3] = {nullptr, nullptr, nullptr};
  for (PcdField& field : fields) {
    const bool valid_size =
        field.size == 1 || field.size == 2 || field.size == 4 || field.size == 8;
    if (!valid_size || field.count < 1 ||
        (field.type != 'F' && field.type != 'I' && field.type != 'U') ||
        (field.type == 'F' && field.size < 4)) {
      fail("bad SIZE/TYPE/COUNT for field '" + field.name + "'");
    }
    field.offset = point_size;
    field.column = columns;
    point_size += field.size * field.count;
    columns += field.count;
  }
  for (const PcdField& field : fields) {
    if (field.name == "x") xyz[0] = &field;
    if (field.name == "y") xyz[1] = &field;
    if (field.name == "z") xyz[2] = &field;
  }
  if (!xyz[0] || !xyz[1] || !xyz[2]) fail("the PCD file has no x, y and z fields");
  PointCloud cloud;
  cloud.reserve(static_cast<size_t>(std::min<long long>(points, 100'000'000)));
  if (data == "ascii") {
    std::vector<double> values(columns);
    while (static_cast<long long>(cloud.size()) < points && std::getline(in, line)) {
      std::istringstream words(line);
      for (double& value : values) {
        if (!(words >> value)) fail("bad data line '" + line + "'");
      }
      cloud.emplace_back(values[xyz[0]->column], values[xyz[1]->column], values[xyz[2]->column]);
    }
  } else if (data == "binary") {
    std::vector<char> point(point_size);
    while (static_cast<long long>(cloud.size()) < points && in.read(point.data(), point_size)) {
      cloud.emplace_back(Decode(&point[xyz[0]->offset], *xyz[0]),
                         Decode(&point[xyz[1]->offset], *xyz[1]),
                         Decode(&point[xyz[2]->offset], *xyz[2]));
    }
  } else {
    fail("DATA " + data + " is not supported (expected ascii or binary)");
  }
  if (static_cast<long long>(cloud.size()) < points) {
    fail("the file ends after " + std::to_string(cloud.size()) + " of " + std::to_string(points) +
         " points");
  }
  return cloud;
}

PointCloud ReadPointCloud(const std::filesystem::path& path) {
  const std::string extension = path.extension().string();
  if (extension == ".ply") return ReadPly(path);
  if (extension == ".pcd") return ReadPcd(path);
  throw core::InputError(path.string() + ": unknown point cloud format '" + extension +
                         "' (expected .ply or .pcd)");
}

}  // namespace perch::mapping
