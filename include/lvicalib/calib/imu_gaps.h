// Gaps in the IMU stream. The filter and the preintegration integrate the
// IMU between consecutive samples; across a gap of many sample periods that
// integration is not what the noise model describes (a 0.5 s gap during
// motion put the smoothed T_I_C 4.7e8 m off), so the calibration runs on the
// longest gap-free stretch and says what it left out.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lvicalib/sensor_data.h"

namespace lvicalib {

struct ImuGapOptions {
  /// A gap is a stamp difference above this many median sample periods.
  /// Drivers drop single samples routinely (a gap of 2 periods); 10 periods
  /// (25 ms at 400 Hz, 100 ms at 100 Hz) is far above that and still short
  /// against the motion of a hand-held or vehicle rig.
  double max_gap_periods = 10.0;
};

struct ImuGapReport {
  double median_period_s = 0;
  int gaps = 0;                 ///< stamp differences above the limit
  double largest_gap_s = 0;
  int64_t largest_gap_at_ns = 0;  ///< the stamp before the largest gap
  size_t kept_begin = 0, kept_end = 0;  ///< the stretch kept, [begin, end) of the input
  size_t input_samples = 0;
  /// One line for the log: the gaps and what was kept.
  std::string Describe() const;
};

/// Finds the gaps of `imu` (time-ordered) and keeps its longest gap-free
/// stretch in place.
ImuGapReport KeepLongestContinuousStretch(std::vector<ImuSample>* imu, const ImuGapOptions& options = {});

}  // namespace lvicalib
