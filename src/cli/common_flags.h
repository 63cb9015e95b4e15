// Flags shared by several subcommands (defined once, in common_flags.cc).
#pragma once

#include <memory>
#include <string>

#include <gflags/gflags.h>

#include "lvicalib/config/camchain.h"
#include "lvicalib/config/target_config.h"
#include "lvicalib/io/sensor_source.h"
#include "lvicalib/status.h"

DECLARE_string(bag);
DECLARE_string(cam);
DECLARE_string(imu);
DECLARE_string(target);
DECLARE_string(rig);
DECLARE_string(lidar_topic);
DECLARE_string(out);
DECLARE_bool(force);
DECLARE_int32(threads);
DECLARE_string(cache_dir);

namespace lvicalib::cli {

/// Logs the error and returns the exit code 1 (STYLE.md section 7).
int Fail(const Status& status);

/// What the camera commands open from --bag, --cam and --target: the
/// configs, the recording and its camera topic (cam0's rostopic or its
/// /compressed sibling).
struct CameraInputs {
  CameraChain chain;
  BoardTarget target;
  std::unique_ptr<SensorSource> source;
  std::string topic;
  const CameraConfig& camera() const { return chain.cameras.front(); }
};
StatusOr<CameraInputs> OpenCameraInputs();

/// The rig YAML's camchain, imu and target files fill --cam, --imu and
/// --target where those flags are not given (a flag wins over the rig).
/// Fails when --rig cannot be loaded.
Status UseRigFilePaths();

/// The detection cache folder from --cache-dir: ~/.cache/lvicalib (or
/// $XDG_CACHE_HOME/lvicalib) by default, created; empty for 'none'.
std::string DetectionCacheDir();

}  // namespace lvicalib::cli
