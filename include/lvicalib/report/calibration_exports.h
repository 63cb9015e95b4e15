// The calibration in the formats of the tools a user drops it into, written
// by `lvicalib calibrate` beside results.yaml, from the smoothed solution
// (the filtered one with --no-batch):
//
//   camchain-imucam.yaml      Kalibr's camchain: cam0 with its intrinsics,
//                             T_cam_imu (= T_C_I) and timeshift_cam_imu
//   lidar-imu.yaml            the same form for the LiDAR: lidar0 with
//                             rostopic, T_lidar_imu (= T_L_I) and
//                             timeshift_lidar_imu
//   tf_static.yaml            a tf2_msgs/TFMessage with imu -> lidar and
//                             imu -> camera (`rostopic pub -l /tf_static
//                             tf2_msgs/TFMessage -f tf_static.yaml`; the
//                             ROS 2 command lines in its comment)
//   static_transforms.launch  ROS 1 tf2_ros static_transform_publisher nodes
//                             for the same transforms
//   extrinsics.urdf           a URDF with the IMU, LiDAR and camera links
//                             and the two fixed <joint>s to paste into a
//                             robot's description
//
// Only the files of the sensors the mode calibrated are written. The time
// offsets keep the project's meaning: a sample stamped t_S was taken at IMU
// time t_S + dt_I_S, which is Kalibr's timeshift_cam_imu. A parent -> child
// transform of tf and URDF is the child's pose in the parent, T_parent_child:
// T_I_L for imu -> lidar. Frame names are the header.frame_id of each
// topic's first message; a sensor whose recording has none, or whose frame
// id is not a ROS name, gets "imu", "lidar" or "camera", said in the file.
#pragma once

#include <string>
#include <vector>

#include "lvicalib/calib/calibration_report.h"
#include "lvicalib/status.h"

namespace lvicalib {

struct ExportedFile {
  std::string name;  ///< "camchain-imucam.yaml", ...
  std::string contents;
};

/// The solution the exported files carry: the smoothed one, else the
/// filtered.
ReportedSolution ExportedSolution(const CalibrationReport& report);

/// The files for `report`, in the order of the list above.
std::vector<ExportedFile> FormatExportFiles(const CalibrationReport& report);

/// Every name FormatExportFiles can produce (an --out folder's own files).
const std::vector<std::string>& ExportFileNames();

/// Writes FormatExportFiles(report) into `dir`, each file under a temporary
/// name until complete; returns the names written. Errors name the file.
StatusOr<std::vector<std::string>> WriteExportFiles(const std::string& dir, const CalibrationReport& report);

/// The frame name used for a sensor: `frame_id` without a leading '/', or
/// `fallback` when that is empty or not made of ROS name characters
/// (letters, digits, '_', '-', '.', '/'); `*note` then says why.
std::string ExportFrameName(const std::string& frame_id, const std::string& fallback, std::string* note);

}  // namespace lvicalib
