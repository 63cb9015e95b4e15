#include "lvicalib/ekf/initialization.h"

#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/SVD>

#include "lvicalib/units.h"

namespace lvicalib {

StatusOr<StillStart> EstimateStillStart(const std::vector<ImuSample>& s, double gravity,
                                        const StillStartOptions& o) {
  if (s.size() < 10) return Status::Error("too few IMU samples for a still start");
  const StillSpan span = FindStillStart(s, o);
  const size_t end = span.end;
  const double gyro_max = span.thresholds.gyro_radps, accel_max = span.thresholds.accel_mps2;
  const double first_gyro = span.first_gyro_spread, first_accel = span.first_accel_spread;
  StillStart out;
  out.duration_s = span.duration_s;
  if (out.duration_s < o.min_duration_s) {
    char window[32];
    std::snprintf(window, sizeof(window), "%g", o.window_s);
    char least[32];
    std::snprintf(least, sizeof(least), "%g", o.min_duration_s);
    return Status::Error("no still start of at least " + std::string(least) + " s (found " + std::to_string(out.duration_s) +
                         " s; the first " + std::string(window) + " s spread " + std::to_string(first_gyro) + " rad/s and " +
                         std::to_string(first_accel) + " m/s^2 against " + std::to_string(gyro_max) + " and " +
                         std::to_string(accel_max) + " for still): gravity cannot be initialised from the IMU alone");
  }
  Vec3 a = Vec3::Zero(), w = Vec3::Zero();
  for (size_t k = 0; k < end; ++k) {
    a += s[k].accel_I;
    w += s[k].omega_I;
  }
  a /= end;
  w /= end;
  out.b_g = w;
  if (!(std::abs(a.norm() - gravity) <= o.max_gravity_relative_error * gravity)) {
    char buf[400];
    std::snprintf(buf, sizeof(buf),
                  "the accelerometer reads %.3g m/s^2 at rest over the first %.2f s (mean (%.3g, %.3g, %.3g)), "
                  "but gravity is %.4g m/s^2 (more than %.0f %% off)%s",
                  a.norm(), out.duration_s, a.x(), a.y(), a.z(), gravity,
                  100 * o.max_gravity_relative_error,
                  a.norm() < 1e-6 ? ": the accelerometer is all zero"
                  : std::abs(a.norm() - 1.0) < 0.3 ? ": its unit looks like g, not m/s^2" : "");
    return Status::Error(buf);
  }
  // At rest the specific force is -g: g_I = -a (rescaled to the local magnitude).
  out.g_I = -a.normalized() * gravity;
  // R_W_I with z_W up: R_W_I^T (0,0,-g) = g_I, i.e. R_W_I (-g_I / g) = e_z.
  out.q_W_I = Quat::FromTwoVectors(-out.g_I.normalized(), Vec3::UnitZ());
  return out;
}

StatusOr<HandEyeResult> HandEyeRotation(const std::vector<RelativeRotationPair>& pairs,
                                        const HandEyeOptions& options) {
  const double min_angle_deg = options.min_angle_deg;
  Mat3 H = Mat3::Zero();
  int used = 0, gyro_turns = 0, sensor_turns = 0;
  double gyro_max = 0;
  const double min_angle = min_angle_deg * kRadPerDeg;
  for (const auto& p : pairs) {
    const Vec3 a = LogQuat<double>(p.q_Ia_Ib), b = LogQuat<double>(p.q_Xa_Xb);
    gyro_max = std::max(gyro_max, a.norm());
    gyro_turns += a.norm() >= min_angle;
    sensor_turns += b.norm() >= min_angle;
    if (a.norm() < min_angle || b.norm() < min_angle) continue;
    H += a * b.transpose();
    ++used;
  }
  if (used < 3) {
    // Say which side is short: the rig's motion (the gyro) or the sensor's poses.
    std::string why;
    if (pairs.size() < 3) {
      why = "only " + std::to_string(pairs.size()) + " pairs of sensor poses to compare (the sensor's front-end "
            "produced too few poses)";
    } else if (gyro_turns < 3) {
      why = "the gyro turned by at least " + std::to_string(min_angle_deg) + " degrees in only " +
            std::to_string(gyro_turns) + " of " + std::to_string(pairs.size()) + " pairs (largest " +
            std::to_string(gyro_max * kDegPerRad) + " degrees): the rig barely rotates";
    } else {
      why = "the gyro turned by at least " + std::to_string(min_angle_deg) + " degrees in " +
            std::to_string(gyro_turns) + " of " + std::to_string(pairs.size()) + " pairs, the sensor's poses in " +
            std::to_string(sensor_turns) + ": the sensor's poses do not follow the motion (a front-end failure, or "
            "a clock offset)";
    }
    return Status::Error("hand-eye rotation: only " + std::to_string(used) + " relative rotations of at least " +
                         std::to_string(min_angle_deg) + " degrees (need 3): " + why);
  }
  const Mat3 R = NearestRotation(H);
  HandEyeResult out;
  out.q_I_X = Quat(R).normalized();
  out.singular_values = Eigen::JacobiSVD<Mat3>(H).singularValues();
  out.pairs = used;
  double sum = 0;
  for (const auto& p : pairs) {
    const Vec3 a = LogQuat<double>(p.q_Ia_Ib), b = LogQuat<double>(p.q_Xa_Xb);
    if (a.norm() < min_angle || b.norm() < min_angle) continue;
    sum += (a - R * b).squaredNorm();
  }
  out.rms_deg = std::sqrt(sum / used) * kDegPerRad;
  const double ratio = out.singular_values(1) / std::max(out.singular_values(0), 1e-30);
  if (ratio < options.min_singular_ratio) {
    return Status::Error("hand-eye rotation is degenerate: the relative rotations span fewer than two axes "
                         "(second/first singular value " + std::to_string(ratio) +
                         "); rotate the rig about at least two axes");
  }
  return out;
}

}  // namespace lvicalib
