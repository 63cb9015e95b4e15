// The data model shared by the filter and the batch: the calibration modes,
// what the front-ends and the initialisation hand over (CalibrationData),
// the filter's nodes and the observations placed on them.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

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
  const PoseTrajectory* gyro = nullptr;  ///< IntegrateGyro at still.b_g (carries gravity to the first image)
  // LiDAR (modes with the LiDAR).
  SensorSource* source = nullptr;
  std::string lidar_topic;
  TimeFieldSpec lidar_time;
  ScanFilterOptions scan_filter;
  /// The LiDAR's point-to-plane noise sigma_n, m (the rig's range_noise_m,
  /// else measured by the initialisation's odometry): the matchers' and the
  /// board-plane RANSAC's thresholds follow it (frontend/scan_matcher.h).
  double lidar_point_noise_m = 0;
  /// The scan matcher's settings (CalibrationOptions::matcher); its
  /// point_noise_m is lidar_point_noise_m.
  ScanMatcherOptions matcher;
  ScanMatcherOptions MatcherBase() const {
    ScanMatcherOptions o = matcher;
    o.point_noise_m = lidar_point_noise_m;
    return o;
  }
  // Initial extrinsics and their 1-sigma ([rotation rad; translation m]).
  Pose T_I_C0, T_I_L0;
  Vec6 sigma_I_C0 = Vec6::Constant(0.3), sigma_I_L0 = Vec6::Constant(0.3);
  // Initial clock offsets (t_I = t_S + dt_I_S, s) and their 1-sigma; a
  // sigma of 0 holds the offset (--fixed-time-offsets).
  double dt_I_C0 = 0, dt_I_L0 = 0;
  double sigma_dt_I_C0 = 0, sigma_dt_I_L0 = 0;
  /// Optional prior means for the batch (the camchain's timeshift_cam_imu).
  std::optional<double> prior_dt_I_C;

  /// Streams every sweep of the LiDAR topic to `on_scan`, with progress
  /// under `stage` on a terminal.
  Status ForEachSweep(const std::string& stage, bool progress, const std::function<void(LidarScan&&)>& on_scan) const;
};

/// The filter's state at a measurement time: the nodes of the batch problem.
/// Its time t_ns is on the IMU clock: an image stamped t_C is placed at
/// t_C + dt_I_C and a sweep stamped t_L at t_L + dt_I_L with the offsets
/// in use then, so node.t_ns - stamp is the offset it was placed with.
struct TrajectoryNode {
  int64_t t_ns = 0;
  Pose T_W_I;
  Vec3 v_W = Vec3::Zero(), b_g = Vec3::Zero(), b_a = Vec3::Zero();
  Vec3 omega_I = Vec3::Zero();  ///< bias-corrected angular rate at t_ns, rad/s
  int frame = -1;  ///< index into CalibrationData::frames, if an image was used here
  int64_t scan_stamp_ns = -1;  ///< the LiDAR stamp of the sweep placed here, if any
};

/// A scan-matching pose of the sweep at `node` in the LiDAR frame of the
/// sweep at `reference_node` (the first matched sweep, or for the batch
/// with BatchOptions::scan_pose_reference the previous), with its
/// covariance (residuals/lidar_imu_pose.h).
struct ScanPoseObservation {
  int reference_node = -1;
  int node = -1;
  Pose T_Lref_Lk;
  Mat6 covariance = Mat6::Identity();
};


/// A sweep's board plane and the next image's (node indices), with 1-sigma.
struct PlanePairObservation {
  int scan_node = -1, frame_node = -1;
  PlaneObservation plane_L, plane_C;
  PlaneCovariance covariance_L = PlaneCovariance::Zero(), covariance_C = PlaneCovariance::Zero();
};

using Mat14 = Eigen::Matrix<double, 14, 14>;

}  // namespace lvicalib
