// What "still" means for an IMU, written once: the spread of its samples
// over a short window against thresholds from its stated noise. Used by the
// still start of the initialisation (ekf/initialization.h), the gyro bias
// of `detect`'s deskew (imu_integration.h) and the recording summary of
// `info` (io/recording_summary.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lvicalib/lie.h"
#include "lvicalib/sensor_data.h"

namespace lvicalib {

struct StillStartOptions {
  /// Kalibr densities (rad/s/sqrt(Hz), m/s^2/sqrt(Hz)); at rest a sample's
  /// 1-sigma per axis is density * sqrt(rate). 0: use the fixed spreads.
  double gyroscope_noise_density = 0, accelerometer_noise_density = 0;
  /// A window is still while its total spread (over the 3 axes) is within
  /// spread_sigmas of the noise's: 3 (a window of 25+ samples at rest stays
  /// far below it; motion exceeds it within a few samples).
  double spread_sigmas = 3.0;
  /// Without densities: rad/s and m/s^2 (a tactical IMU at 400 Hz).
  double gyro_spread = 0.03, accel_spread = 0.15;
  /// The window, s: 0.25 s holds 25+ samples at 100 Hz and ends the still
  /// start within a quarter second of the first motion.
  double window_s = 0.25;
  /// A still start shorter than this, s, is none: 0.5 s averages the gyro
  /// bias and gravity over 50+ samples at 100 Hz.
  double min_duration_s = 0.5;
  /// At rest |mean specific force| must be within this fraction of the rig's
  /// gravity: 0.3 (2.9 m/s^2) admits a consumer MEMS zero-g offset of
  /// +-150 mg on every axis (0.26 g in all), while an accelerometer that
  /// reads zero, or reports g instead of m/s^2, is 90-100 % off.
  double max_gravity_relative_error = 0.3;
};

/// The largest spread a still window may show, total over the three axes.
struct StillThresholds {
  double gyro_radps = 0, accel_mps2 = 0;
};
/// From the densities at the stream's rate (Hz), else the fixed spreads.
StillThresholds StillThresholdsFor(const StillStartOptions& options, double rate_hz);

/// Running sums of one window of samples.
struct ImuWindowSpread {
  /// A window of fewer samples is never judged still (its spread says nothing).
  static constexpr int64_t kMinSamples = 5;
  int64_t n = 0;
  Vec3 sum_w = Vec3::Zero(), sum_w2 = Vec3::Zero(), sum_a = Vec3::Zero(), sum_a2 = Vec3::Zero();
  void Add(const ImuSample& s);
  double GyroSpread() const;   ///< rad/s, total over the axes
  double AccelSpread() const;  ///< m/s^2
  bool IsStill(const StillThresholds& t) const {
    return n >= kMinSamples && GyroSpread() <= t.gyro_radps && AccelSpread() <= t.accel_mps2;
  }
};

/// The still start: consecutive windows from the first sample while each is
/// still (a window of fewer than kMinSamples, or the stream's end, stops it).
struct StillSpan {
  size_t end = 0;          ///< samples [0, end) are still
  double duration_s = 0;   ///< from the first sample to the last still one
  StillThresholds thresholds;
  double first_gyro_spread = 0, first_accel_spread = 0;  ///< the first window's, for messages
};
StillSpan FindStillStart(const std::vector<ImuSample>& samples, const StillStartOptions& options);

}  // namespace lvicalib
