#include "core/csv_format.h"

#include <cstdio>

namespace perch::core {

std::string FixedDecimals(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

std::string PoseCsv(const SE3d& T) {
  const Eigen::Vector3d& t = T.translation();
  const Eigen::Quaterniond& q = T.quaternion();
  std::string csv;
  for (int i = 0; i < 3; ++i) csv += FixedDecimals(t[i], 5) + ',';
  for (double c : {q.x(), q.y(), q.z()}) csv += FixedDecimals(c, 7) + ',';
  return csv + FixedDecimals(q.w(), 7);
}

}  // namespace perch::core
