// `lvicalib simulate`: writes a recording of a scenario with everything a
// calibration needs and its ground truth:
//   DIR/data.bag          sensor_msgs/Imu, PointCloud2, Image or CompressedImage
//   DIR/camchain.yaml     Kalibr format, intrinsics only (no T_cam_imu: no initial guess)
//   DIR/imu.yaml          Kalibr format
//   DIR/target.yaml       Kalibr checkerboard
//   DIR/rig.yaml          the project's rig YAML (LiDAR topic, gravity)
//   DIR/gt.yaml           true extrinsics, intrinsics, noise, biases, board, offsets
//   DIR/gt_trajectory.csv true IMU pose, velocity and biases at every IMU sample
// Files are written under temporary names and renamed at the end, so a
// failed run leaves what was in DIR before intact.
#pragma once

#include <optional>
#include <string>

#include "lvicalib/sim/scenario.h"
#include "lvicalib/io/recording_writer.h"
#include "lvicalib/status.h"

namespace lvicalib::sim {

struct SimulateOptions {
  std::string out_dir;
  std::optional<uint64_t> seed;        ///< overrides the scenario's
  std::optional<double> duration_s;    ///< overrides the scenario's
  int threads = 0;                     ///< 0: all cores
  bool progress = true;
  /// kRos1: DIR/data.bag; kSqlite3: the rosbag2 folder DIR/data/
  /// (metadata.yaml, data_0.db3), the same messages in CDR.
  RecordingFormat format = RecordingFormat::kRos1;
};

/// The recording's path in `out_dir` for `format`: data.bag or data.
std::string RecordingPath(const std::string& out_dir, RecordingFormat format);

struct SimulateReport {
  int64_t imu_samples = 0, scans = 0, images = 0;
  int64_t bag_bytes = 0;
  double wall_s = 0;
};

StatusOr<SimulateReport> Simulate(Scenario scenario, const SimulateOptions& options);

/// Writes the Kalibr/rig/ground-truth files of a scenario into `dir` (part of
/// Simulate; exposed for tests).
Status WriteScenarioFiles(const Scenario& s, const std::string& dir, const std::string& suffix);

}  // namespace lvicalib::sim
