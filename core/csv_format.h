#pragma once
// Number formatting of perch's CSV logs (run folders): fixed decimals, and a pose as
// "tx,ty,tz,qx,qy,qz,qw" in TUM order.

#include <string>

#include "core/se3.h"

namespace perch::core {

// printf's "%.*f".
std::string FixedDecimals(double value, int decimals);
// Positions with 5 decimals, quaternion components with 7.
std::string PoseCsv(const SE3d& T);

}  // namespace perch::core
