// The filter's initial state and covariance P0 (internal to lvicalib_calib):
// where the filter starts (the first accepted image with the camera, the
// still start without) and how well that start is known.
#pragma once

#include <cstddef>

#include "lvicalib/calib/extrinsic_filter_run.h"

namespace lvicalib {

struct FilterStart {
  ImuState x0;
  Vec3 g_W = Vec3::Zero();
  ExtrinsicEkf::MatX P0;
  size_t imu_index = 0;  ///< the last IMU sample at or before the start
  ImuSample sample;      ///< the IMU sample at the start (interpolated)
};

/// Fails when the start lies outside the IMU stream or the camera modes
/// lack the gyro's orientation (CalibrationData::gyro).
StatusOr<FilterStart> InitialFilterState(const CalibrationData& d, CalibrationMode mode, const FilterRunOptions& o);

}  // namespace lvicalib
