#pragma once
// Little-endian binary encoding of plain values, for perch's own files (recorded
// measurements, docs/measurements.md). The reader checks what it reads and names the file
// and byte offset of the first problem (core::InputError).

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "core/se3.h"

namespace perch::core {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the byte codec copies native values as little-endian");

class ByteWriter {
 public:
  template <class T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void PutDoubles(const double* values, size_t n);
  // A pose as 7 doubles [p, q.x, q.y, q.z, q.w].
  void PutPose(const SE3d& T);
  void PutCount(size_t n) { Put(static_cast<uint32_t>(n)); }
  void PutFlag(bool flag) { Put(static_cast<uint8_t>(flag)); }
  void PutBytes(const std::string& bytes) { bytes_.append(bytes); }
  std::string Take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  // `name` (the file) prefixes every error; `base` is the offset of `bytes` in it.
  ByteReader(std::string_view bytes, std::string name, size_t base = 0)
      : bytes_(bytes), name_(std::move(name)), base_(base) {}

  template <class T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    Need(sizeof(T));
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  double GetFinite();
  void GetFinite(double* values, size_t n);
  // A pose as PutPose writes it; the quaternion must be within 1e-6 of unit length.
  std::array<double, 7> GetPoseArray();
  SE3d GetPose();
  // A byte that must be 0 or 1.
  bool GetFlag();
  // A count of items of at least `min_item_bytes` each that must fit in what is left.
  size_t GetCount(size_t min_item_bytes);
  // A reader of the next n bytes (errors name their offset in the whole file).
  ByteReader Section(size_t n);
  bool done() const { return offset_ == bytes_.size(); }
  size_t offset() const { return offset_; }
  // Throws core::InputError for what was found at offset `at` of this reader's bytes.
  [[noreturn]] void Fail(size_t at, const std::string& what) const;

 private:
  void Need(size_t n) const;

  std::string_view bytes_;
  std::string name_;
  size_t base_ = 0;
  size_t offset_ = 0;
};

}  // namespace perch::core
