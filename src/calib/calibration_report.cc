#include "lvicalib/calib/calibration_report.h"

#include <cmath>

namespace lvicalib {

namespace {

template <typename Solution>
ReportedSolution From(const std::string& label, const Solution& s) {
  ReportedSolution r;
  r.label = label;
  r.has_I_C = UsesCamera(s.mode);
  r.has_I_L = UsesLidar(s.mode);
  r.T_I_C = s.T_I_C;
  r.T_I_L = s.T_I_L;
  r.covariance = s.covariance;
  r.dt_I_C_s = s.dt_I_C_s;
  r.dt_I_L_s = s.dt_I_L_s;
  r.covariance_with_offsets = s.covariance_with_offsets;
  return r;
}

template <typename Solution>
ReportedSolution Combine(const Solution& camera_imu, const Solution& lidar_imu) {
  ReportedSolution r;
  r.label = "individual";
  r.has_I_C = r.has_I_L = true;
  r.T_I_C = camera_imu.T_I_C;
  r.T_I_L = lidar_imu.T_I_L;
  r.covariance.block<6, 6>(0, 0) = camera_imu.covariance.template block<6, 6>(0, 0);
  r.covariance.block<6, 6>(6, 6) = lidar_imu.covariance.template block<6, 6>(6, 6);
  r.dt_I_C_s = camera_imu.dt_I_C_s;
  r.dt_I_L_s = lidar_imu.dt_I_L_s;
  r.covariance_with_offsets.topLeftCorner<12, 12>() = r.covariance;
  r.covariance_with_offsets(12, 12) = camera_imu.covariance_with_offsets(12, 12);
  r.covariance_with_offsets(13, 13) = lidar_imu.covariance_with_offsets(13, 13);
  // Each offset's correlation with its own sensor's extrinsic.
  r.covariance_with_offsets.block<1, 6>(12, 0) = camera_imu.covariance_with_offsets.template block<1, 6>(12, 0);
  r.covariance_with_offsets.block<6, 1>(0, 12) = camera_imu.covariance_with_offsets.template block<6, 1>(0, 12);
  r.covariance_with_offsets.block<1, 6>(13, 6) = lidar_imu.covariance_with_offsets.template block<1, 6>(13, 6);
  r.covariance_with_offsets.block<6, 1>(6, 13) = lidar_imu.covariance_with_offsets.template block<6, 1>(6, 13);
  return r;
}

}  // namespace

ReportedSolution FromFilter(const std::string& label, const FilterSolution& s) {
  ReportedSolution r = From(label, s);
  r.filter = &s;
  return r;
}
ReportedSolution FromBatch(const std::string& label, const BatchSolution& s) {
  ReportedSolution r = From(label, s);
  r.batch = &s;
  return r;
}
ReportedSolution CombineIndividual(const FilterSolution& c, const FilterSolution& l) { return Combine(c, l); }
ReportedSolution CombineIndividual(const BatchSolution& c, const BatchSolution& l) { return Combine(c, l); }

}  // namespace lvicalib
