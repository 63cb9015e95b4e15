// Unit conversions, one name for each direction:
//   angle_rad = angle_deg * kRadPerDeg,   angle_deg = angle_rad * kDegPerRad.
// (Earlier files had a `kDeg` that meant degrees-to-radians in some and
// radians-to-degrees in another.)
#pragma once

#include <cmath>

#include "lvicalib/lie.h"

namespace lvicalib {

inline constexpr double kRadPerDeg = M_PI / 180.0;
inline constexpr double kDegPerRad = 180.0 / M_PI;

/// A pose as the reports show it: [roll, pitch, yaw] in degrees
/// (lie.h's RpyFromRotation), then [x, y, z] in metres.
inline Vec6 RpyXyzDegM(const Pose& T) {
  Vec6 v;
  v << RpyFromRotation(T.R()) * kDegPerRad, T.t;
  return v;
}

/// The 1-sigma of a pose covariance [rotation rad; translation m] in the
/// same units: degrees, then metres.
inline Vec6 SigmaDegM(const Mat6& P) {
  Vec6 s = P.diagonal().cwiseMax(0.0).cwiseSqrt();
  s.head<3>() *= kDegPerRad;
  return s;
}

}  // namespace lvicalib
