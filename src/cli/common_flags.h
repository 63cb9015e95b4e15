// Flags shared by several subcommands (defined once, in common_flags.cc).
#pragma once

#include <string>

#include <gflags/gflags.h>

DECLARE_string(bag);
DECLARE_string(cam);
DECLARE_string(imu);
DECLARE_string(target);
DECLARE_string(rig);
DECLARE_string(lidar_topic);
DECLARE_string(out);
DECLARE_int32(threads);
DECLARE_string(cache_dir);

namespace lvicalib::cli {

/// The detection cache folder from --cache-dir: ~/.cache/lvicalib (or
/// $XDG_CACHE_HOME/lvicalib) by default, created; empty for 'none'.
std::string DetectionCacheDir();

}  // namespace lvicalib::cli
