// Clock offsets without a guess (DESIGN.md section 3, "Clock offsets"): the
// angle a sensor turned through between two of its samples is the angle the
// gyro turned through over the same interval of IMU time, whatever the
// extrinsic rotation (conjugation keeps the angle). With the sensor's
// intervals [t_a, t_b] on its own clock and the gyro's orientation R_W_I(t),
//   cost(dt) = mean_i ( angle_S,i - angle(R_W_I(t_a + dt)^T R_W_I(t_b + dt)) )^2
// is searched on a grid over [-max_abs_s, max_abs_s], then refined below one
// grid step by a parabola through the three best points; t_I = t_S + dt_I_S.
//
// sigma_s, the offset's 1-sigma, is the least-squares one of that cost:
// sigma^2 = 2 cost(dt) / (N cost''(dt)), N intervals. It assumes independent
// interval errors, so it is a lower bound: the estimators start from
// max(sigma_s, a prior width).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lvicalib/pose_trajectory.h"
#include "lvicalib/time.h"
#include "lvicalib/status.h"

namespace lvicalib {

/// A sensor's relative rotation over [t_a_ns, t_b_ns] of its own clock.
struct RotationInterval {
  int64_t t_a_ns = 0, t_b_ns = 0;
  double angle_rad = 0;
};

struct TimeOffsetSearchOptions {
  /// Offsets searched, s. Cameras on USB are 5-50 ms late and some drivers
  /// stamp at the end of a 100 ms sweep; 0.5 s covers both with margin.
  double max_abs_s = 0.5;
  /// Grid step, s: below a fifth of the fastest motion's period (about
  /// 1 s on hand-held or robot calibration sequences) the cost is unimodal
  /// between grid points.
  double step_s = 0.002;
};

struct TimeOffsetEstimate {
  double dt_s = 0;       ///< t_I = t_S + dt_s
  double sigma_s = 0;    ///< least-squares 1-sigma (a lower bound, above)
  double rms_rad = 0;    ///< angle residual RMS at dt_s
  double zero_rms_rad = 0;  ///< the same at dt = 0, for comparison
  int intervals = 0;
  /// "dt = -25.03 ms (1-sigma 0.05 ms, 590 intervals, angle RMS 0.012 deg; 1.4 deg at 0)"
  std::string Describe() const;
};

/// Fails, with the counts, when fewer than `min_intervals` intervals lie in
/// the gyro's span at every searched offset, or when the sensor turns less
/// than 1 degree over all of them (nothing to correlate).
StatusOr<TimeOffsetEstimate> EstimateTimeOffset(const std::vector<RotationInterval>& intervals,
                                                const PoseTrajectory& gyro, const TimeOffsetSearchOptions& options,
                                                int min_intervals = 20);

}  // namespace lvicalib
