// Unit conversions, one name for each direction:
//   angle_rad = angle_deg * kRadPerDeg,   angle_deg = angle_rad * kDegPerRad.
// (Earlier files had a `kDeg` that meant degrees-to-radians in some and
// radians-to-degrees in another.)
#pragma once

#include <cmath>

namespace lvicalib {

inline constexpr double kRadPerDeg = M_PI / 180.0;
inline constexpr double kDegPerRad = 180.0 / M_PI;

}  // namespace lvicalib
