#include "lvicalib/calib/extrinsic_filter_run.h"

#include <algorithm>
#include <cstdio>
#include <chrono>
#include <cmath>
#include <optional>

#include <Eigen/Dense>

#include "lvicalib/imu_integration.h"
#include "lvicalib/logging.h"
#include "lvicalib/progress.h"
#include "lvicalib/units.h"
#include "filter_driver.h"
#include "filter_initial_state.h"

namespace lvicalib {

StatusOr<FilterSolution> RunExtrinsicFilter(const CalibrationData& d, CalibrationMode mode,
                                            const FilterRunOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (d.imu == nullptr || d.imu->size() < 2) return Status::Error("the filter needs the IMU stream");
  if (UsesCamera(mode) && (d.camera == nullptr || d.frames.empty())) {
    return Status::Error("mode " + CalibrationModeName(mode) + " needs accepted board images, and there are none");
  }
  if (UsesLidar(mode) && (d.source == nullptr || d.lidar_topic.empty())) {
    return Status::Error("mode " + CalibrationModeName(mode) +
                         " needs the LiDAR topic (--lidar-topic or lidar.topic in the rig YAML)");
  }

  auto start = InitialFilterState(d, mode, o);
  if (!start.ok()) return start.status();
  ExtrinsicEkf::Options eo;
  eo.pixel_sigma = o.measurement.pixel_sigma;
  eo.gate_probability = o.gate_probability;
  eo.model_odometry_drift = o.model_odometry_drift;
  eo.scan_reference = o.scan_reference;
  ExtrinsicEkf ekf(start->x0, start->g_W, d.T_I_C0, d.T_I_L0, d.dt_I_C0, d.dt_I_L0, start->P0, d.noise, eo);
  FilterDriver driver(d, mode, o, &ekf, start->imu_index, start->sample);

  FilterSolution out;
  out.mode = mode;
  if (UsesLidar(mode)) {
    std::optional<ScanToMapMatcher> matcher;
    LVICALIB_RETURN_IF_ERROR(d.ForEachSweep("filter (" + CalibrationModeName(mode) + ")", o.progress,
                                            [&](LidarScan&& scan) { driver.HandleScan(std::move(scan), &matcher, &out); }));
    if (out.scans_matched < 10) {
      std::string why;
      for (const auto& [reason, n] : driver.refused_) why += "; refused (" + reason + "...) " + std::to_string(n);
      if (driver.deskew_failed_ > 0) why += "; outside the IMU stream " + std::to_string(driver.deskew_failed_);
      if (driver.empty_sweeps_ > 0) why += "; without a valid point " + std::to_string(driver.empty_sweeps_);
      if (out.scans == 0 && driver.sweeps_before_start_ + driver.sweeps_past_end_ > 0) {
        // No sweep inside the IMU stream at all: a clock problem, not a matching one.
        char span[300];
        std::snprintf(span, sizeof(span),
                      ": none of the %lld sweeps lies within the IMU stream (sweeps %.3f to %.3f s, IMU %.3f "
                      "to %.3f s on the IMU clock); the LiDAR and IMU stamps are not on one clock",
                      static_cast<long long>(driver.sweeps_before_start_ + driver.sweeps_past_end_),
                      NsToSeconds(driver.first_sweep_ns_), NsToSeconds(driver.last_sweep_ns_),
                      NsToSeconds(d.imu->front().t_ns), NsToSeconds(d.imu->back().t_ns));
        return Status::Error(d.source->path() + " '" + d.lidar_topic + "'" + span);
      }
      return Status::Error(d.source->path() + " '" + d.lidar_topic + "': the filter's scan matching matched only " +
                           std::to_string(out.scans_matched) + " of " + std::to_string(out.scans) + " sweeps" + why +
                           " (point noise " + std::to_string(1e3 * d.lidar_point_noise_m) +
                           " mm): the LiDAR-IMU extrinsic cannot be estimated");
    }
    for (const auto& [why, n] : driver.refused_) {
      out.warnings.push_back(std::to_string(n) + " sweeps not matched (" + why + "...)");
    }
    if (driver.deskew_failed_ > 0) {
      out.warnings.push_back(std::to_string(driver.deskew_failed_) + " sweeps outside the filter's IMU span");
    }
  }
  driver.Finish();

  out.T_I_C = ekf.T_I_C();
  out.T_I_L = ekf.T_I_L();
  out.covariance = ekf.P().block<12, 12>(ExtrinsicEkf::kC, ExtrinsicEkf::kC);
  out.dt_I_C_s = ekf.dt_I_C();
  out.dt_I_L_s = ekf.dt_I_L();
  {
    int idx[14];
    for (int i = 0; i < 12; ++i) idx[i] = ExtrinsicEkf::kC + i;
    idx[12] = ExtrinsicEkf::kDtC;
    idx[13] = ExtrinsicEkf::kDtL;
    for (int i = 0; i < 14; ++i)
      for (int j = 0; j < 14; ++j) out.covariance_with_offsets(i, j) = ekf.P()(idx[i], idx[j]);
  }
  out.g_W = ekf.g_W();
  out.b_g = ekf.imu().b_g;
  out.b_a = ekf.imu().b_a;
  out.corner_updates = ekf.updates();
  out.scan_updates = ekf.scan_updates();
  out.plane_updates = ekf.plane_updates();
  out.rejected = ekf.rejected();
  out.singular_updates = ekf.singular();
  if (out.singular_updates > 0) {
    LOG(WARNING) << "filter (" << CalibrationModeName(mode) << "): " << out.singular_updates
                 << " updates refused, their innovation covariance not positive definite";
  }
  out.corner_gated = ekf.corner_gated();
  out.scan_gated = ekf.scan_gated();
  out.plane_gated = ekf.plane_gated();
  out.history = std::move(driver.history);
  out.nodes = std::move(driver.nodes);
  out.first_scan_node = driver.first_scan_node;
  out.scan_poses = std::move(driver.scan_poses);
  out.scan_noise_scale = driver.scan_noise.scale();
  out.plane_pairs = std::move(driver.plane_pairs);
  if (!out.T_I_C.Matrix().allFinite() || !out.T_I_L.Matrix().allFinite() || !out.covariance.allFinite()) {
    return Status::Error("the filter diverged (non-finite state) in mode " + CalibrationModeName(mode));
  }
  // Directions the data did not inform: sigma still above half its prior.
  static const char* kDof[6] = {"roll", "pitch", "yaw", "x", "y", "z"};
  auto check = [&](const char* name, const Vec6& sigma, const Vec6& prior) {
    for (int i = 0; i < 6; ++i) {
      if (sigma(i) > 0.5 * prior(i)) {
        out.warnings.push_back(std::string(name) + " " + kDof[i] + " is weakly observed: 1-sigma " +
                               std::to_string(i < 3 ? sigma(i) * kDegPerRad : sigma(i)) + (i < 3 ? " deg" : " m") +
                               " against a prior of " + std::to_string(i < 3 ? prior(i) * kDegPerRad : prior(i)));
      }
    }
  };
  if (UsesCamera(mode)) check("T_I_C", out.SigmaI_C(), d.sigma_I_C0);
  if (UsesLidar(mode)) check("T_I_L", out.SigmaI_L(), d.sigma_I_L0);
  auto check_dt = [&](const char* name, double sigma, double prior) {
    if (prior > 0 && sigma > 0.5 * prior) {
      out.warnings.push_back(std::string(name) + " is weakly observed: 1-sigma " + std::to_string(sigma * 1e3) +
                             " ms against a prior of " + std::to_string(prior * 1e3) + " ms");
    }
  };
  if (UsesCamera(mode)) check_dt("dt_I_C", out.SigmaDtI_C(), d.sigma_dt_I_C0);
  if (UsesLidar(mode)) check_dt("dt_I_L", out.SigmaDtI_L(), d.sigma_dt_I_L0);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace lvicalib
