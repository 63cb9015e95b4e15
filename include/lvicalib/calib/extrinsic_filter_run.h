// One pass of the error-state EKF over a recording (DESIGN.md section 5):
// IMU propagation, the board corners of every accepted image, the
// scan-matching pose of every LiDAR sweep against the first, and the board
// plane of a sweep against that of the next image, in time order. Each sweep
// is motion-compensated with the filter's own propagation and T_I_L just
// before it is matched, so the compensation improves as the filter converges.
//
// Frame W: the board frame B in the modes with the camera (the filter starts
// at the first accepted image, T_W_I = T_C_B^-1 T_I_C^-1); in the LiDAR-IMU
// mode, the gravity-aligned IMU frame of the still start (yaw and position
// are a gauge: held by a tight prior).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lvicalib/calib/extrinsic_chain.h"
#include "lvicalib/camera_model.h"
#include "lvicalib/ekf/extrinsic_ekf.h"
#include "lvicalib/ekf/initialization.h"
#include "lvicalib/frontend/board_plane.h"
#include "lvicalib/frontend/camera_frontend.h"
#include "lvicalib/frontend/scan_matcher.h"
#include "lvicalib/io/sensor_source.h"

namespace lvicalib {

enum class CalibrationMode { kJoint, kCameraImu, kLidarImu };
std::string CalibrationModeName(CalibrationMode m);  ///< "joint", "camera-imu", "lidar-imu"
StatusOr<CalibrationMode> ParseCalibrationMode(const std::string& name);
inline bool UsesCamera(CalibrationMode m) { return m != CalibrationMode::kLidarImu; }
inline bool UsesLidar(CalibrationMode m) { return m != CalibrationMode::kCameraImu; }

/// What the front-ends and the initialization hand to the filter.
struct CalibrationData {
  // Camera (modes with the camera).
  const CameraModel* camera = nullptr;
  std::vector<Vec3> corners_B;               ///< board corners by id
  std::vector<const CameraFrame*> frames;    ///< accepted, in time order
  std::optional<BoardExtent> board_extent;   ///< for the camera-LiDAR planes
  // IMU.
  const std::vector<ImuSample>* imu = nullptr;
  ImuNoise noise;
  StillStart still;
  // LiDAR (modes with the LiDAR).
  SensorSource* source = nullptr;
  std::string lidar_topic;
  TimeFieldSpec lidar_time;
  ScanFilterOptions scan_filter;
  // Initial extrinsics and their 1-sigma ([rotation rad; translation m]).
  Pose T_I_C0, T_I_L0;
  Vec6 sigma_I_C0 = Vec6::Constant(0.3), sigma_I_L0 = Vec6::Constant(0.3);
};

struct FilterRunOptions {
  double pixel_sigma = 0.5;  ///< corner noise, px
  /// Scan-pose noise: the matcher's covariance (inverse of its information)
  /// times `scan_covariance_scale`, plus these floors (1-sigma) for what the
  /// matcher cannot see: the map's own error and residual distortion.
  double scan_covariance_scale = 10.0;
  double scan_rotation_floor_deg = 0.03;
  double scan_translation_floor_m = 0.003;
  /// Board-plane noise in the LiDAR (floors on the fit's own uncertainty)
  /// and in the camera (floors on the PnP covariance).
  double lidar_plane_angle_deg = 0.15, lidar_plane_distance_m = 0.003;
  double camera_plane_angle_deg = 0.03, camera_plane_distance_m = 0.0005;
  /// A sweep's board plane is searched only with an accepted image this near.
  double plane_image_window_s = 0.1;
  double history_period_s = 0.05;  ///< history rows at most this often
  bool progress = true;
};

/// One row of the filter's history: the extrinsics as [roll, pitch, yaw]
/// degrees and [x, y, z] metres, with their 3-sigma in the same units.
struct FilterHistoryRow {
  double t_s = 0;  ///< since the filter's start
  Vec6 I_C, I_L, three_sigma_I_C, three_sigma_I_L;
};

struct FilterSolution {
  CalibrationMode mode = CalibrationMode::kJoint;
  Pose T_I_C, T_I_L;
  Mat12 covariance = Mat12::Zero();  ///< [dT_I_C; dT_I_L], rotation then translation
  Vec3 g_W = Vec3::Zero(), b_g = Vec3::Zero(), b_a = Vec3::Zero();
  int corner_updates = 0, scan_updates = 0, plane_updates = 0, rejected = 0;
  int64_t scans = 0, scans_matched = 0, planes_found = 0;
  std::vector<std::string> warnings;  ///< weakly observed directions, skipped data
  std::vector<FilterHistoryRow> history;
  double wall_s = 0;

  ChainedExtrinsic T_C_L() const { return ChainCameraLidar(T_I_C, T_I_L, covariance); }
  Vec6 SigmaI_C() const { return covariance.block<6, 6>(0, 0).diagonal().cwiseSqrt(); }
  Vec6 SigmaI_L() const { return covariance.block<6, 6>(6, 6).diagonal().cwiseSqrt(); }
};

/// Fails, saying what is missing, when the mode's data is not there (no
/// accepted images, no LiDAR topic) or the filter diverges (NaN).
StatusOr<FilterSolution> RunExtrinsicFilter(const CalibrationData& data, CalibrationMode mode,
                                            const FilterRunOptions& options);

}  // namespace lvicalib
