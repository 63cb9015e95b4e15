#include "lvicalib/ekf/initialization.h"

#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/SVD>

namespace lvicalib {

StatusOr<StillStart> EstimateStillStart(const std::vector<ImuSample>& s, double gravity,
                                        const StillStartOptions& o) {
  if (s.size() < 10) return Status::Error("too few IMU samples for a still start");
  const int64_t t0 = s.front().t_ns;
  // Thresholds from the stated noise at the stream's rate, else the fixed ones.
  double gyro_max = o.gyro_spread, accel_max = o.accel_spread;
  const double span = NsToSeconds(s.back().t_ns - s.front().t_ns);
  if (o.gyroscope_noise_density > 0 && o.accelerometer_noise_density > 0 && span > 0) {
    const double rate = (s.size() - 1) / span;
    gyro_max = o.spread_sigmas * std::sqrt(3.0 * rate) * o.gyroscope_noise_density;
    accel_max = o.spread_sigmas * std::sqrt(3.0 * rate) * o.accelerometer_noise_density;
  }
  double first_gyro = 0, first_accel = 0;  // the first window's spreads, for the message
  // Grow the window in 0.25 s steps while each step is still.
  size_t end = 0;
  size_t i = 0;
  while (i < s.size()) {
    const int64_t w0 = s[i].t_ns;
    Vec3 sw = Vec3::Zero(), sw2 = Vec3::Zero(), sa = Vec3::Zero(), sa2 = Vec3::Zero();
    size_t j = i;
    for (; j < s.size() && s[j].t_ns - w0 < 250000000; ++j) {
      sw += s[j].omega_I;
      sw2 += s[j].omega_I.cwiseAbs2();
      sa += s[j].accel_I;
      sa2 += s[j].accel_I.cwiseAbs2();
    }
    const double n = static_cast<double>(j - i);
    if (n < 5 || j == s.size()) break;
    const double gyro_sd = std::sqrt(std::max(0.0, (sw2 / n - (sw / n).cwiseAbs2()).sum()));
    const double acc_sd = std::sqrt(std::max(0.0, (sa2 / n - (sa / n).cwiseAbs2()).sum()));
    if (i == 0) {
      first_gyro = gyro_sd;
      first_accel = acc_sd;
    }
    if (gyro_sd > gyro_max || acc_sd > accel_max) break;
    end = j;
    i = j;
  }
  StillStart out;
  out.duration_s = end > 0 ? NsToSeconds(s[end - 1].t_ns - t0) : 0.0;
  if (out.duration_s < 0.5) {
    return Status::Error("no still start of at least 0.5 s (found " + std::to_string(out.duration_s) +
                         " s; the first 0.25 s spread " + std::to_string(first_gyro) + " rad/s and " +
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
                                        double min_angle_deg) {
  Mat3 H = Mat3::Zero();
  int used = 0, gyro_turns = 0, sensor_turns = 0;
  double gyro_max = 0;
  const double min_angle = min_angle_deg * M_PI / 180.0;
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
            std::to_string(gyro_max * 180 / M_PI) + " degrees): the rig barely rotates";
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
  out.rms_deg = std::sqrt(sum / used) * 180 / M_PI;
  const double ratio = out.singular_values(1) / std::max(out.singular_values(0), 1e-30);
  if (ratio < 1e-2) {
    return Status::Error("hand-eye rotation is degenerate: the relative rotations span fewer than two axes "
                         "(second/first singular value " + std::to_string(ratio) +
                         "); rotate the rig about at least two axes");
  }
  return out;
}

}  // namespace lvicalib
