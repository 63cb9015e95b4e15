#include "lvicalib/sim/sensors.h"

#include <cmath>

#include "lvicalib/units.h"

namespace lvicalib::sim {

uint64_t FrameSeed(uint64_t seed, uint64_t stream, uint64_t index) {
  // splitmix64 over the three words.
  uint64_t z = seed * 0x9E3779B97F4A7C15ull ^ (stream + 0x632BE59BD9B4E019ull) * 0xBF58476D1CE4E5B9ull ^
               (index + 1) * 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Timeline::Timeline(const Scenario& s) {
  t0_ns = SecondsToNs(s.start_time_s);
  imu_period_s = 1.0 / s.imu.rate_hz;
  imu_samples = static_cast<int>(std::floor(s.duration_s / imu_period_s + 1e-9)) + 1;
  scan_period_s = 1.0 / s.lidar.rate_hz;
  // Sweeps and frames start after the first IMU sample so that the IMU
  // brackets every measurement.
  first_scan_s = 0.5 * scan_period_s;
  scans = std::max(0, static_cast<int>(std::floor((s.duration_s - first_scan_s) / scan_period_s)));
  image_period_s = 1.0 / s.camera.rate_hz;
  first_image_s = 0.37 * image_period_s;
  images = std::max(0, static_cast<int>(std::floor((s.duration_s - first_image_s) / image_period_s)) + 1);
}

int64_t Timeline::StampNs(double t_s, double clock_offset_s) const {
  return t0_ns + SecondsToNs(t_s - clock_offset_s);
}

SimScan SimulateLidarScan(const Scenario& s, const Timeline& tl, const RigMotion& motion,
                          const Scene& scene, int k) {
  const LidarSimConfig& c = s.lidar;
  SimScan out;
  out.start_s = tl.ScanStart(k);
  LidarScan& scan = out.scan;
  scan.stamp_ns = tl.StampNs(out.start_s, c.dt_I_L_s);
  scan.frame_id = c.frame_id;
  scan.width = static_cast<uint32_t>(c.columns);
  scan.height = static_cast<uint32_t>(c.beams);
  scan.points.reserve(static_cast<size_t>(c.beams) * c.columns);
  out.hit.reserve(scan.points.capacity());

  std::mt19937_64 rng(FrameSeed(s.seed, 1, k));
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Pose T_I_L = s.T_I_L();
  // Beam directions in L: beam 0 the highest elevation (as Ouster numbers them).
  std::vector<double> cos_el(c.beams), sin_el(c.beams);
  for (int b = 0; b < c.beams; ++b) {
    const double el_deg = c.beams == 1 ? 0.5 * (c.max_elevation_deg + c.min_elevation_deg)
                                       : c.max_elevation_deg - b * (c.max_elevation_deg - c.min_elevation_deg) /
                                                                   (c.beams - 1);
    cos_el[b] = std::cos(el_deg * kRadPerDeg);
    sin_el[b] = std::sin(el_deg * kRadPerDeg);
  }
  const double column_period_s = 1.0 / (c.rate_hz * c.columns);
  for (int col = 0; col < c.columns; ++col) {
    const double dt = col * column_period_s;
    const Pose T_W_L = motion.At(out.start_s + dt).T_W_I * T_I_L;
    const double az = 2.0 * M_PI * col / c.columns;
    const double ca = std::cos(az), sa = std::sin(az);
    const int32_t dt_ns = static_cast<int32_t>(std::llround(dt * 1e9));
    for (int b = 0; b < c.beams; ++b) {
      const Vec3 d_L(cos_el[b] * ca, cos_el[b] * sa, sin_el[b]);
      SurfaceKind kind;
      const double r = scene.Cast(T_W_L.t, T_W_L.q * d_L, &kind);
      // Draw the noise for every ray so that the stream does not depend on
      // which rays hit.
      const double r_meas = r + c.range_noise_m * noise(rng);
      const bool dropped = uniform(rng) < c.dropout;
      if (dropped || !std::isfinite(r) || r_meas < c.min_range_m || r_meas > c.max_range_m) {
        continue;
      }
      LidarPoint& p = scan.points.emplace_back();
      p.p_L = (d_L * r_meas).cast<float>();
      p.intensity = kind == SurfaceKind::kBoard ? 200.0f : 60.0f;
      p.dt_ns = dt_ns;
      p.ring = static_cast<uint16_t>(b);
      p.column = static_cast<uint16_t>(col);
      out.hit.push_back(kind);
    }
  }
  return out;
}

ImuSimulator::ImuSimulator(const Scenario& s, const Timeline& tl, const RigMotion& motion)
    : s_(s),
      tl_(tl),
      motion_(motion),
      g_W_(0, 0, -s.gravity_m_s2),
      b_g_(s.imu.initial_gyro_bias),
      b_a_(s.imu.initial_accel_bias),
      rng_(FrameSeed(s.seed, 3, 0)) {}

ImuSample ImuSimulator::Next(RigState* truth, Vec3* b_g, Vec3* b_a) {
  const ImuSimConfig& c = s_.imu;
  const double t = tl_.ImuTime(k_);
  const RigState x = motion_.At(t);
  const double sqrt_rate = std::sqrt(c.rate_hz);
  const double sqrt_dt = std::sqrt(tl_.imu_period_s);
  ImuSample m;
  m.t_ns = tl_.StampNs(t, 0.0);
  Vec3 n_g, n_a;
  for (int i = 0; i < 3; ++i) n_g(i) = n_(rng_);
  for (int i = 0; i < 3; ++i) n_a(i) = n_(rng_);
  // Discrete white noise: density / sqrt(dt) = density * sqrt(rate).
  m.omega_I = x.omega_I + b_g_ + c.gyroscope_noise_density * sqrt_rate * n_g;
  m.accel_I = x.T_W_I.q.conjugate() * (x.a_W - g_W_) + b_a_ +
              c.accelerometer_noise_density * sqrt_rate * n_a;
  if (truth) *truth = x;
  if (b_g) *b_g = b_g_;
  if (b_a) *b_a = b_a_;
  // Bias random walk to the next sample: step = density * sqrt(dt).
  for (int i = 0; i < 3; ++i) b_g_(i) += c.gyroscope_random_walk * sqrt_dt * n_(rng_);
  for (int i = 0; i < 3; ++i) b_a_(i) += c.accelerometer_random_walk * sqrt_dt * n_(rng_);
  ++k_;
  return m;
}

}  // namespace lvicalib::sim
