#include "lvicalib/imu_integration.h"

namespace lvicalib {

NavState IntegrateImu(const NavState& x,
                      const ImuSample& a,
                      const ImuSample& b,
                      const Vec3& g_W,
                      const Vec3& b_g,
                      const Vec3& b_a) {
  const double dt = NsToSeconds(b.t_ns - a.t_ns);
  const Vec3 w = 0.5 * (a.omega_I + b.omega_I) - b_g;
  const Vec3 f = 0.5 * (a.accel_I + b.accel_I) - b_a;
  const Quat q_mid = x.T_W_I.q * ExpQuat<double>(Vec3(0.5 * dt * w));
  const Vec3 a_W = q_mid * f + g_W;
  NavState out;
  out.T_W_I = Pose(x.T_W_I.q * ExpQuat<double>(Vec3(dt * w)),
                   x.T_W_I.t + x.v_W * dt + 0.5 * dt * dt * a_W);
  out.v_W = x.v_W + dt * a_W;
  return out;
}

}  // namespace lvicalib
