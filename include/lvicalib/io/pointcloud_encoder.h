// Encoding of lvicalib::LidarScan into the PointCloud2 layouts that real
// drivers publish (simulator and tests). The inverse of PointCloudDecoder for
// the conventions listed in pointcloud_decoder.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

enum class LidarDriverLayout {
  /// ouster_ros: x y z (f32) @0/4/8, intensity f32 @16, t u32 ns @20,
  /// reflectivity u16 @24, ring u16 @26, ambient u16 @28, range u32 @32; step 48.
  kOuster,
  /// velodyne_pointcloud XYZIRT: x y z f32 @0/4/8, intensity f32 @16,
  /// ring u16 @20, time f32 s @24; step 32.
  kVelodyne,
  /// Hesai: x y z f32 @0/4/8, intensity f32 @16, timestamp f64 absolute s
  /// @24, ring u16 @32; step 48.
  kHesai,
  /// Livox-style: x y z f32 @0/4/8, intensity f32 @12, tag u8 @16, line u8
  /// @17, offset_time u32 ns @20; step 24.
  kLivox,
};

StatusOr<LidarDriverLayout> ParseLidarDriverLayout(const std::string& name);
std::string LidarDriverLayoutName(LidarDriverLayout layout);

/// Encodes `scan.points`. With organized = true the cloud is height x width
/// (scan.height x scan.width, both required), each point stored at
/// [ring][column], empty cells all zeros as Ouster publishes no-returns;
/// otherwise 1 x N in the order given. `big_endian` writes the bytes
/// big-endian and sets the flag.
StatusOr<RawCloud> EncodeCloud(LidarDriverLayout driver,
                                   const LidarScan& scan,
                                   bool organized,
                                   bool big_endian = false);

}  // namespace lvicalib
