// Helpers shared by the board-plane tests: the xyz of a decoded cloud, and a
// board prediction perturbed as a rough extrinsic would perturb it.
#pragma once

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "lvicalib/lie.h"
#include "lvicalib/io/pointcloud_decoder.h"

namespace lvicalib {
namespace testing {

/// The finite, non-zero xyz points of a decoded cloud (float32 x, y, z fields).
inline std::vector<Vec3> XyzOf(const RawCloud& c) {
  int ox = -1, oy = -1, oz = -1;
  for (const auto& f : c.layout.fields) {
    if (f.name == "x") ox = f.offset;
    if (f.name == "y") oy = f.offset;
    if (f.name == "z") oz = f.offset;
  }
  std::vector<Vec3> out;
  if (ox < 0 || oy < 0 || oz < 0) return out;
  const size_t n = size_t(c.layout.width) * c.layout.height;
  for (size_t i = 0; i < n; ++i) {
    float x, y, z;
    const uint8_t* p = c.data.data() + i * c.layout.point_step;
    std::memcpy(&x, p + ox, 4);
    std::memcpy(&y, p + oy, 4);
    std::memcpy(&z, p + oz, 4);
    if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z) && (x != 0 || y != 0 || z != 0)) out.emplace_back(x, y, z);
  }
  return out;
}

/// A board centre frame at `c` with normal `n` (z) and x along `x_hint`,
/// shifted by `shift_m` and tilted by `tilt_deg` about random directions.
inline Pose PerturbedPrediction(const Vec3& c, const Vec3& n, const Vec3& x_hint, std::mt19937& rng,
                                double shift_m, double tilt_deg) {
  const Vec3 x = (x_hint - x_hint.dot(n) * n).normalized();
  Mat3 R;
  R.col(0) = x;
  R.col(1) = n.cross(x);
  R.col(2) = n;
  std::normal_distribution<double> g(0, 1);
  const Vec3 axis = Vec3(g(rng), g(rng), g(rng)).normalized();
  const Vec3 dir = Vec3(g(rng), g(rng), g(rng)).normalized();
  return Pose(ExpSO3(axis * tilt_deg * M_PI / 180) * R, c + shift_m * dir);
}

}  // namespace testing
}  // namespace lvicalib
