// Strapdown integration of IMU samples on SO(3) x R^3 (DESIGN.md section 2
// IMU model: w_m = w + b_g + n_g, a_m = R_W_I^T (a_W - g_W) + b_a + n_a).
// One step between two samples uses the mean of their bias-corrected
// measurements (midpoint rule): second-order accurate in the step.
#pragma once

#include "lvicalib/lie.h"
#include "lvicalib/sensor_data.h"

namespace lvicalib {

struct NavState {
  Pose T_W_I;                  ///< IMU pose in W
  Vec3 v_W = Vec3::Zero();     ///< IMU velocity in W, m/s
};

/// Propagates `x` from sample a to sample b (dt = b.t_ns - a.t_ns).
///   w = (w_a + w_b)/2 - b_g,  f = (a_a + a_b)/2 - b_a,
///   R+ = R Exp(w dt),  a_W = R Exp(w dt / 2) f + g_W,
///   p+ = p + v dt + a_W dt^2 / 2,  v+ = v + a_W dt.
NavState IntegrateImu(const NavState& x,
                      const ImuSample& a,
                      const ImuSample& b,
                      const Vec3& g_W,
                      const Vec3& b_g,
                      const Vec3& b_a);

}  // namespace lvicalib
