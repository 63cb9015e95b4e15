#include "lvicalib/imu_integration.h"

namespace lvicalib {

NavState IntegrateImu(const NavState& x,
                      const ImuSample& a,
                      const ImuSample& b,
                      const Vec3& g_W,
                      const Vec3& b_g,
                      const Vec3& b_a) {
  const double dt = NsToSeconds(b.t_ns - a.t_ns);
  const Vec3 w_a = a.omega_I - b_g, w_b = b.omega_I - b_g;
  // Rotation increment for a rate linear in time, to third order (Magnus):
  // the mean rate plus the commutator term dt^2/12 (w_a x w_b).
  const Vec3 theta = 0.5 * dt * (w_a + w_b) + (dt * dt / 12.0) * w_a.cross(w_b);
  const Quat q_b = x.T_W_I.q * ExpQuat<double>(theta);
  // Specific force rotated into W at both ends, plus gravity; trapezoid for
  // v, and the exact double integral of a linear a_W for p.
  const Vec3 a_W_a = x.T_W_I.q * (a.accel_I - b_a) + g_W;
  const Vec3 a_W_b = q_b * (b.accel_I - b_a) + g_W;
  NavState out;
  out.T_W_I = Pose(q_b, x.T_W_I.t + x.v_W * dt + dt * dt / 6.0 * (2.0 * a_W_a + a_W_b));
  out.v_W = x.v_W + 0.5 * dt * (a_W_a + a_W_b);
  return out;
}

}  // namespace lvicalib
