// What `lvicalib calibrate` writes from a CalibrationReport
// (calib/calibration_report.h): results.yaml, timings.yaml, the filter's
// history CSV and the terminal table (rows: individual camera-IMU,
// individual LiDAR-IMU, their chain, joint filtered and smoothed; with a
// ground truth, the truth and error rows).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "lvicalib/calib/calibration_report.h"

namespace lvicalib {

/// results.yaml: filtered, smoothed, individual.
Status WriteResultsYaml(const std::string& path, const CalibrationReport& report);
/// timings.yaml: the run's wall time and the batch's solve and covariance
/// times, apart from results.yaml so that it is byte-identical across runs.
/// `stages`: the wall time of each stage of the run in order ("imu_read",
/// "camera", "lidar_read", "lidar_init", "filter_joint", "batch_joint", ...).
Status WriteTimingsYaml(const std::string& path, const CalibrationReport& report, double wall_s,
                        const std::vector<std::pair<std::string, double>>& stages = {});
/// t_s, then per DoF of T_I_C and T_I_L the value and its 3-sigma bound
/// (degrees for roll/pitch/yaw, metres for x/y/z).
Status WriteFilterHistoryCsv(const std::string& path, const FilterSolution& s);
/// The terminal table.
std::string FormatCalibrationTable(const CalibrationReport& report);

}  // namespace lvicalib
