// Reads every stream of an opened recording the way the commands do: the
// first IMU and PointCloud2 topic and every image topic, checking the
// reader's guarantees (strictly increasing stamps per topic, finite values).
#pragma once

#include <cstdlib>
#include <string>

#include "lvicalib/io/sensor_source.h"

namespace lvicalib::fuzz {

inline void ReadEverything(SensorSource& source) {
  StreamRequest request;
  for (const TopicInfo& t : source.Topics()) {
    if (IsRosType(t.type, kImuType) && request.imu_topic.empty()) request.imu_topic = t.name;
    if (IsRosType(t.type, kPointCloud2Type) && request.lidar_topic.empty()) request.lidar_topic = t.name;
    if (IsRosType(t.type, kImageType) || IsRosType(t.type, kCompressedImageType)) {
      request.camera_topics.push_back(t.name);
    }
  }
  int64_t last_imu = INT64_MIN, last_scan = INT64_MIN;
  StreamHandlers handlers;
  handlers.on_imu = [&](const ImuSample& s) {
    if (s.t_ns <= last_imu || !s.omega_I.allFinite() || !s.accel_I.allFinite()) std::abort();
    last_imu = s.t_ns;
  };
  handlers.on_scan = [&](LidarScan&& scan) {
    if (scan.stamp_ns <= last_scan) std::abort();
    last_scan = scan.stamp_ns;
    for (const auto& p : scan.points) {
      if (!p.p_L.allFinite()) std::abort();
    }
  };
  handlers.on_image = [&](ImageMessage&&) {};
  StreamReport report;
  (void)source.Read(request, handlers, &report);
}

/// Opens `path` with `open` (OpenBag, OpenMcap, ...): a refusal must name
/// the path, an opened recording is read whole.
template <typename Open>
void OpenAndReadEverything(const std::string& path, Open open) {
  auto source = open(path);
  if (!source.ok()) {
    if (source.status().message().find(path) == std::string::npos) std::abort();
    return;
  }
  ReadEverything(**source);
}

}  // namespace lvicalib::fuzz
