// What a calibration reports (CalibrationReport): its solutions as
// reported, with their covariances, the sensors' names, the quality
// warnings; report/results_files.h writes them (results.yaml, the filter's
// history, timings.yaml, the terminal table).
#pragma once

#include <optional>
#include <utility>
#include <string>
#include <vector>

#include "lvicalib/calib/batch_refinement.h"
#include "lvicalib/calib/extrinsic_filter_run.h"
#include "lvicalib/config/camchain.h"
#include "lvicalib/config/ground_truth.h"

namespace lvicalib {

/// A solution as reported: which extrinsics it holds and their covariance.
struct ReportedSolution {
  std::string label;  ///< table row, e.g. "joint filtered"
  bool has_I_C = false, has_I_L = false;
  Pose T_I_C, T_I_L;
  Mat12 covariance = Mat12::Zero();  ///< [dT_I_C; dT_I_L]
  /// Clock offsets (t_I = t_S + dt_I_S, s) and the 14x14 covariance
  /// [dT_I_C; dT_I_L; d dt_I_C; d dt_I_L].
  double dt_I_C_s = 0, dt_I_L_s = 0;
  Mat14 covariance_with_offsets = Mat14::Zero();
  double SigmaDtI_C() const { return std::sqrt(std::max(0.0, covariance_with_offsets(12, 12))); }
  double SigmaDtI_L() const { return std::sqrt(std::max(0.0, covariance_with_offsets(13, 13))); }
  const FilterSolution* filter = nullptr;  ///< biases, gravity, counts (if from a filter)
  const BatchSolution* batch = nullptr;    ///< covariances, residuals, iterations (if from the batch)
};

ReportedSolution FromFilter(const std::string& label, const FilterSolution& s);
/// The individual solutions side by side: T_I_C of the camera-IMU run, T_I_L
/// of the LiDAR-IMU run, independent (block-diagonal covariance).
ReportedSolution CombineIndividual(const FilterSolution& camera_imu, const FilterSolution& lidar_imu);
ReportedSolution FromBatch(const std::string& label, const BatchSolution& s);
ReportedSolution CombineIndividual(const BatchSolution& camera_imu, const BatchSolution& lidar_imu);

/// The sensors as the recording names them: their topics and the
/// header.frame_id of their first message ("" where the recording has none,
/// as in the folder format), for the files other tools read
/// (report/calibration_exports.h).
struct SensorNames {
  std::string imu_topic, imu_frame_id;
  std::string camera_topic, camera_frame_id;  ///< camera_topic: the camchain's rostopic
  std::string lidar_topic, lidar_frame_id;
};

struct CalibrationReport {
  std::string mode;
  SensorNames sensors;
  /// The camera as the camchain gave it (modes with the camera), for the
  /// camchain written back with the calibrated T_cam_imu.
  std::optional<CameraConfig> camera;
  ReportedSolution filtered;
  std::optional<FilterSolution> camera_imu, lidar_imu;  ///< --compare-individual
  std::optional<BatchSolution> smoothed;                ///< unless --no-batch
  std::optional<BatchSolution> smoothed_camera_imu, smoothed_lidar_imu;
  std::optional<GroundTruth> truth;
  /// calib/quality_checks.h: empty for a plain success; otherwise the run is
  /// written with `status: suspect` and these reasons.
  std::vector<std::string> quality_warnings;
  /// The IMU's still start: its length (from the first sample used) and the
  /// mean gyro rate over it, the filter's initial gyro bias.
  double still_duration_s = 0;
  Vec3 still_gyro_mean_radps = Vec3::Zero();
  /// The estimation settings the run used, as the body of a YAML
  /// `estimation:` block indented by 2 (calib/estimation_settings.h);
  /// written last in results.yaml.
  std::string estimation_settings_yaml;
};

}  // namespace lvicalib
