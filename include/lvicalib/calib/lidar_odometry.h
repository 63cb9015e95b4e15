// Scan-to-map LiDAR odometry over a recording, before the filter exists
// (initialization of R_I_L, `lvicalib detect`). Each sweep is optionally
// motion-compensated by the gyro rotation and by the velocity of the IMU's
// origin over the last matches, filtered, and matched against the map of
// ScanToMapMatcher (frame L1 = the first matched scan).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "lvicalib/frontend/scan_matcher.h"
#include "lvicalib/io/sensor_source.h"
#include "lvicalib/pose_trajectory.h"

namespace lvicalib {

struct LidarOdometryOptions {
  ScanFilterOptions filter;
  ScanMatcherOptions matcher;
  int64_t end_ns = INT64_MAX;  ///< scans stamped later are not read
  /// Deskewing reads the gyro at the sweep's stamps plus this (t_I = t_L + dt_I_L);
  /// the matches keep the LiDAR's own stamps.
  int64_t dt_I_L_ns = 0;
  bool progress = true;
};

struct LidarOdometry {
  std::vector<ScanMatch> matches;  ///< accepted matches, in time order
  /// Per match, when the pose holds relative to its stamp: 0 for a deskewed
  /// sweep (the deskew's reference is the stamp), the mean per-point time
  /// of a sweep matched as recorded (a smeared sweep registers at about
  /// the mean time of its points: half a sweep after a start stamp).
  std::vector<int64_t> pose_time_offset_ns;
  int64_t scans = 0;
  int64_t deskew_failed = 0;       ///< sweeps outside the IMU stream
  std::map<std::string, int64_t> refused;  ///< refused matches by reason
  std::vector<double> match_ms;    ///< filter + match time of each sweep
  TimeFieldSpec time_used;
  double point_noise_m = 0;        ///< the matcher's sigma_n (given or measured on the first sweep)
  double median_residual_m = 0;    ///< median point-to-plane RMS of the accepted matches
  /// "120 scans, 118 matched, refused (...) 2; median 3.1 ms a sweep"
  std::string Describe() const;
};

/// Deskewing: with `gyro` (R_W_I(t) from IntegrateGyro) and `T_I_L`, by the
/// gyro rotation plus the velocity of the last matches; without, the sweeps
/// are matched as recorded. `on_deskewed` sees every deskewed sweep before
/// it is matched. Fails on read errors (missing topic, wrong type).
StatusOr<LidarOdometry> RunLidarOdometry(SensorSource& source, const std::string& topic,
                                         const TimeFieldSpec& time_field, const PoseTrajectory* gyro,
                                         const Pose* T_I_L, const LidarOdometryOptions& options,
                                         const std::function<void(const LidarScan&)>& on_deskewed = {});

}  // namespace lvicalib
