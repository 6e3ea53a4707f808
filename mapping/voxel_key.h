#pragma once
// Voxel keys: a voxel index packed into one uint64_t (21 bits per axis, indices in
// [-2^20, 2^20)), and a flat open-addressing map from keys to dense slot numbers, which
// is several times faster than std::unordered_map for the many short-lived lookups of
// downsampling and map fusion.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

namespace perch::mapping {

constexpr int64_t kVoxelIndexLimit = int64_t{1} << 20;

// Voxel of `p` for edge 1 / inv_voxel_size (voxel i spans [i, i + 1) / inv_voxel_size).
// Returns false for non-finite points and points outside the index range.
inline bool VoxelKeyOf(const Eigen::Vector3f& p, double inv_voxel_size, uint64_t* key) {
  uint64_t packed = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const double scaled = static_cast<double>(p[axis]) * inv_voxel_size;
    // Also false for NaN, which fails every comparison.
    if (!(scaled >= -kVoxelIndexLimit && scaled < kVoxelIndexLimit)) return false;
    // floor() without the libm call: truncation, one down for negative non-integers.
    int64_t index = static_cast<int64_t>(scaled);
    index -= static_cast<double>(index) > scaled;
    packed = (packed << 21) | static_cast<uint64_t>(index + kVoxelIndexLimit);
  }
  *key = packed;
  return true;
}

inline Eigen::Vector3i VoxelIndexOf(uint64_t key) {
  constexpr uint64_t kMask = (uint64_t{1} << 21) - 1;
  const auto axis = [&](int shift) {
    return static_cast<int>(static_cast<int64_t>((key >> shift) & kMask) - kVoxelIndexLimit);
  };
  return Eigen::Vector3i(axis(42), axis(21), axis(0));
}

// Map from voxel keys to slots 0, 1, 2, ... in order of first insertion.
class VoxelSlotMap {
 public:
  static constexpr uint32_t kNone = 0xffffffffu;

  explicit VoxelSlotMap(size_t expected_keys = 0) { Rehash(CapacityFor(expected_keys)); }

  size_t size() const { return size_; }

  // The slot of `key`, adding it as slot size() if new (*inserted tells which).
  uint32_t Insert(uint64_t key, bool* inserted) {
    if (2 * (size_ + 1) > entries_.size()) Rehash(2 * entries_.size());
    size_t i = Home(key);
    while (entries_[i].slot != kNone) {
      if (entries_[i].key == key) {
        *inserted = false;
        return entries_[i].slot;
      }
      i = (i + 1) & mask_;
    }
    entries_[i] = {key, static_cast<uint32_t>(size_++)};
    *inserted = true;
    return entries_[i].slot;
  }

  // The slot of `key`, or kNone.
  uint32_t Find(uint64_t key) const {
    for (size_t i = Home(key); entries_[i].slot != kNone; i = (i + 1) & mask_) {
      if (entries_[i].key == key) return entries_[i].slot;
    }
    return kNone;
  }

 private:
  static size_t CapacityFor(size_t keys) {
    size_t capacity = 16;
    while (capacity < 2 * keys) capacity *= 2;
    return capacity;
  }

  size_t Home(uint64_t key) const {
    return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_);
  }

  // Key and slot side by side: one cache line per probe.
  struct Entry {
    uint64_t key;
    uint32_t slot;
  };

  void Rehash(size_t capacity) {
    std::vector<Entry> old = std::move(entries_);
    entries_.assign(capacity, Entry{0, kNone});
    mask_ = capacity - 1;
    shift_ = 64;
    for (size_t c = capacity; c > 1; c /= 2) --shift_;
    for (const Entry& entry : old) {
      if (entry.slot == kNone) continue;
      size_t j = Home(entry.key);
      while (entries_[j].slot != kNone) j = (j + 1) & mask_;
      entries_[j] = entry;
    }
  }

  std::vector<Entry> entries_;
  size_t mask_ = 0;
  int shift_ = 64;
  size_t size_ = 0;
};

}  // namespace perch::mapping
