// The whole calibration as one library call, what `lvicalib calibrate` runs:
// the IMU's still start and gyro orientation, the camera front-end, the
// clock offsets by rate correlation, the hand-eye rotations, the LiDAR
// initialisation, the filter (and the individual modes' filters), the batch
// refinement of each, and the quality checks. It reads the recording
// through `CalibrationInputs::source` and writes nothing (the detection
// cache aside, when CalibrationOptions::detection_cache_dir is set): the
// caller writes results.yaml and the rest from the CalibrationResult
// (calib/calibration_report.h).
//
// Every estimation tunable the pipeline uses is in CalibrationOptions or in
// the option structs it holds (FilterRunOptions, its
// MeasurementModelOptions, BatchOptions, QualityOptions), with its unit and
// how its default was chosen.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "lvicalib/calib/batch_refinement.h"
#include "lvicalib/calib/calibration_report.h"
#include "lvicalib/calib/extrinsic_filter_run.h"
#include "lvicalib/calib/quality_checks.h"
#include "lvicalib/config/camchain.h"
#include "lvicalib/config/ground_truth.h"
#include "lvicalib/config/imu_config.h"
#include "lvicalib/config/rig_config.h"
#include "lvicalib/config/target_config.h"
#include "lvicalib/io/sensor_source.h"

namespace lvicalib {

/// What a calibration reads. The pointers are not owned and must outlive
/// the call.
struct CalibrationInputs {
  /// The recording (a ROS 1 bag or a folder), with the IMU topic, the
  /// camera topic and the LiDAR topic the modes need.
  SensorSource* source = nullptr;
  ImuConfig imu;  ///< the IMU topic and its noise (imu.yaml)
  /// The rig YAML (default-constructed without one): LiDAR settings,
  /// priors, the board's outline, gravity, the solver's settings.
  RigConfig rig;
  /// Modes with the camera (and compare_individual): the camera, its board
  /// and its topic in `source`.
  const CameraConfig* camera = nullptr;
  std::string camchain_path;  ///< for messages
  const BoardTarget* target = nullptr;
  std::string camera_topic;
  /// Modes with the LiDAR: its PointCloud2 topic in `source`.
  std::string lidar_topic;
  /// A simulated recording's truth: the report gets error rows.
  std::optional<GroundTruth> truth;
};

struct CalibrationOptions {
  CalibrationMode mode = CalibrationMode::kJoint;
  /// Also run the individual camera-IMU and LiDAR-IMU modes (filter and
  /// batch) beside `mode`, for the side-by-side report.
  bool compare_individual = false;
  /// Run the batch refinement after each filter (off: filtered only).
  bool batch = true;

  // Camera.
  /// Frames per second used (0: all): 10 Hz gives the filter and the batch
  /// enough corners (hundreds of frames a minute) at a fraction of the
  /// detection cost of 20-30 Hz cameras.
  double camera_rate_hz = 10.0;
  /// Where detections are cached between runs ("" : no cache).
  std::string detection_cache_dir;
  /// Fewer accepted frames (the whole board seen) than this: the camera
  /// cannot be calibrated (the hand-eye rotation needs pairs of frames a few
  /// degrees apart, and the filter a few seconds of corners).
  int min_accepted_frames = 20;
  /// Corner noise, px (1-sigma); 0: from the detections, as
  /// pixel_sigma_pnp_factor times the median PnP RMS of the accepted frames,
  /// at least min_pixel_sigma_px. The PnP fit absorbs 6 of a frame's 2N
  /// residuals, and the factor 1.5 is a margin for the detector's error the
  /// fit hides: a judgement made when the heuristic came in, not a fit; the
  /// batch's whitened corner RMS (results.yaml) shows whether it suits a
  /// rig. The floor keeps a near-perfect rendering from claiming a
  /// precision no corner detector has.
  double pixel_sigma_px = 0.0;
  double pixel_sigma_pnp_factor = 1.5;
  double min_pixel_sigma_px = 0.05;

  // Initial extrinsics.
  /// The rotation's 1-sigma from the hand-eye solve, deg, and the
  /// translation's without a rig prior, m (zero translation; a lever arm
  /// of a rig fits in 30 cm).
  double initial_rotation_sigma_deg = 2.0;
  double initial_translation_sigma_m = 0.3;
  /// A rig YAML prior further from the hand-eye rotation than this many
  /// sigma (the prior's and the hand-eye's per-pair residual together) is
  /// refused as wrong: 3 sigma, the quality checks' bound.
  double prior_agreement_sigmas = 3.0;

  // LiDAR.
  /// Seconds of motion after the still start used for the LiDAR's
  /// hand-eye rotation and its clock offset (the initialisation's odometry).
  double init_window_s = 20.0;
  /// Memory for the sweeps decoded once (io/sweep_store.h), bytes; 0: off.
  int64_t sweep_store_bytes = 1400000000;
  /// Decode the LiDAR topic on a second reader of the recording while the
  /// IMU and the camera are processed (the results are the same either way).
  bool background_lidar_read = true;

  // Clock offsets.
  /// Hold dt_I_C and dt_I_L at their priors (the camchain's
  /// timeshift_cam_imu, else 0) instead of estimating them.
  bool fixed_time_offsets = false;
  /// 1-sigma of the initial clock offsets in the EKF and of the camchain's
  /// timeshift_cam_imu as a prior, s: ten times the rate correlation's
  /// error on the simulator's suites, so the filter decides.
  double time_offset_sigma_s = 0.005;
  /// Offsets searched by rate correlation, s (either sign), and the
  /// search's grid step (TimeOffsetSearchOptions).
  double max_time_offset_s = 0.5;
  double time_offset_step_s = 0.002;

  /// The hand-eye rotations of the camera and the LiDAR.
  HandEyeOptions hand_eye;
  /// The still start (its noise densities come from imu.yaml).
  StillStartOptions still;
  /// The scan matcher (its point_noise_m from the rig's range_noise_m, else
  /// measured on the first sweep).
  ScanMatcherOptions matcher;
  /// The estimators and the checks.
  FilterRunOptions filter;
  BatchOptions batch_options;
  QualityOptions quality;

  /// Progress on a terminal (stage, count, ETA).
  bool progress = true;
  /// What the run says as it goes (the corner noise used, each filter's and
  /// batch's counts, the clock offsets found): one line at a time, without
  /// the newline. Unset: said nowhere (warnings still go to glog).
  std::function<void(const std::string&)> on_note;
};

/// What the report draws besides the solutions (report/report_data.h).
struct CalibrationEvidence {
  std::vector<ImuSample> imu;                ///< the longest continuous stretch, as used
  std::vector<CameraFrame> accepted_frames;  ///< in time order
  std::optional<BoardExtent> board_extent;   ///< the board's outline in B (the camera-LiDAR planes)
  double lidar_point_noise_m = 0;            ///< the LiDAR's point-to-plane sigma used
  double pixel_sigma_px = 0;                 ///< the corner noise used
  std::vector<std::string> notes;            ///< every line the run said (CalibrationOptions::on_note)
};

struct CalibrationResult {
  CalibrationReport report;
  CalibrationEvidence evidence;
  /// The main mode's filter, for the history CSV.
  FilterSolution filter;
  /// The wall time of each stage in order, a stage that ran more than once
  /// summed ("imu_read", "camera", "lidar_read", "lidar_init",
  /// "filter_joint", "batch_joint", "other", ...), and the whole call, s.
  std::vector<std::pair<std::string, double>> stages_s;
  double wall_s = 0;
};

/// Fails with a message naming the file, topic or setting and the measured
/// values when the inputs cannot be calibrated; a run that finishes but
/// fails a quality check is a result with report.quality_warnings set.
StatusOr<CalibrationResult> Calibrate(const CalibrationInputs& inputs, const CalibrationOptions& options);

}  // namespace lvicalib
