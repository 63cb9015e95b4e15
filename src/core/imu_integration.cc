#include "lvicalib/imu_integration.h"

#include <cmath>

namespace lvicalib {

NavState IntegrateImu(const NavState& x,
                      const ImuSample& a,
                      const ImuSample& b,
                      const Vec3& g_W,
                      const Vec3& b_g,
                      const Vec3& b_a) {
  const double dt = NsToSeconds(b.t_ns - a.t_ns);
  const Vec3 w_a = a.omega_I - b_g, w_b = b.omega_I - b_g;
  const Vec3 theta = MagnusRotationStep(w_a, w_b, dt);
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

namespace lvicalib {

StatusOr<PoseTrajectory> IntegrateGyro(const std::vector<ImuSample>& s, const Vec3& b_g) {
  if (s.size() < 2) return Status::Error("gyro integration needs at least 2 IMU samples");
  std::vector<StampedPose> poses;
  poses.reserve(s.size());
  Quat q = Quat::Identity();
  poses.push_back({s[0].t_ns, Pose()});
  for (size_t k = 1; k < s.size(); ++k) {
    const double dt = NsToSeconds(s[k].t_ns - s[k - 1].t_ns);
    const Vec3 w_a = s[k - 1].omega_I - b_g, w_b = s[k].omega_I - b_g;
    q = (q * ExpQuat<double>(MagnusRotationStep(w_a, w_b, dt))).normalized();
    poses.push_back({s[k].t_ns, Pose(q, Vec3::Zero())});
  }
  return PoseTrajectory::Create(std::move(poses));
}

Vec3 GyroBiasFromStillStart(const std::vector<ImuSample>& s, const StillStartOptions& options) {
  const StillSpan span = FindStillStart(s, options);
  if (span.end == 0 || span.duration_s < options.min_duration_s) return Vec3::Zero();
  Vec3 sum = Vec3::Zero();
  for (size_t k = 0; k < span.end; ++k) sum += s[k].omega_I;
  return sum / static_cast<double>(span.end);  // still: the mean is the bias
}

}  // namespace lvicalib
