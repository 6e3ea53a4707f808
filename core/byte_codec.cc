#include "core/byte_codec.h"

#include <cmath>

#include "core/error.h"

namespace perch::core {

void ByteWriter::PutDoubles(const double* values, size_t n) {
  for (size_t i = 0; i < n; ++i) Put(values[i]);
}

void ByteWriter::PutPose(const SE3d& T) {
  const Eigen::Vector3d& p = T.translation();
  const Eigen::Quaterniond& q = T.quaternion();
  const std::array<double, 7> pose = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
  PutDoubles(pose.data(), pose.size());
}

double ByteReader::GetFinite() {
  const size_t at = offset_;
  const double value = Get<double>();
  if (!std::isfinite(value)) Fail(at, "non-finite number");
  return value;
}

void ByteReader::GetFinite(double* values, size_t n) {
  for (size_t i = 0; i < n; ++i) values[i] = GetFinite();
}

std::array<double, 7> ByteReader::GetPoseArray() {
  const size_t at = offset_;
  std::array<double, 7> pose;
  GetFinite(pose.data(), 7);
  const double norm = Eigen::Vector4d(pose[3], pose[4], pose[5], pose[6]).norm();
  if (std::abs(norm - 1.0) > 1e-6) Fail(at, "quaternion of norm " + std::to_string(norm));
  return pose;
}

SE3d ByteReader::GetPose() {
  const std::array<double, 7> pose = GetPoseArray();
  return SE3d(Eigen::Quaterniond(pose[6], pose[3], pose[4], pose[5]),
              Eigen::Vector3d(pose[0], pose[1], pose[2]));
}

bool ByteReader::GetFlag() {
  const size_t at = offset_;
  const uint8_t flag = Get<uint8_t>();
  if (flag > 1) Fail(at, "flag " + std::to_string(flag) + " (0 or 1)");
  return flag == 1;
}

size_t ByteReader::GetCount(size_t min_item_bytes) {
  const size_t at = offset_;
  const size_t n = Get<uint32_t>();
  if (n * min_item_bytes > bytes_.size() - offset_) {
    Fail(at, "count " + std::to_string(n) + " exceeds the remaining bytes");
  }
  return n;
}

ByteReader ByteReader::Section(size_t n) {
  Need(n);
  ByteReader section(bytes_.substr(offset_, n), name_, base_ + offset_);
  offset_ += n;
  return section;
}

void ByteReader::Fail(size_t at, const std::string& what) const {
  throw InputError(name_ + ": " + what + " at byte " + std::to_string(base_ + at));
}

void ByteReader::Need(size_t n) const {
  if (n > bytes_.size() - offset_) Fail(offset_, "truncated (" + std::to_string(n) + " bytes)");
}

}  // namespace perch::core
