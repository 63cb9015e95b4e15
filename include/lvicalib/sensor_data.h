// The project's sensor data model, free of ROS, PCL and OpenCV types. Every
// reader (ROS1 bag, folder) converts to these once, at the boundary. SI units
// throughout; stamps are int64 nanoseconds (lvicalib/time.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lvicalib/time.h"

namespace lvicalib {

/// One IMU sample in the IMU frame I. Stamp from the message header.
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d omega_I = Eigen::Vector3d::Zero();  ///< angular velocity, rad/s
  Eigen::Vector3d accel_I = Eigen::Vector3d::Zero();  ///< specific force, m/s^2
};

/// The sample at t_ns between a and b (rate and specific force linear in time).
inline ImuSample InterpolateImu(const ImuSample& a, const ImuSample& b, int64_t t_ns) {
  ImuSample m = a;
  const double span = static_cast<double>(b.t_ns - a.t_ns);
  const double w = span > 0 ? static_cast<double>(t_ns - a.t_ns) / span : 0.0;
  m.omega_I += w * (b.omega_I - a.omega_I);
  m.accel_I += w * (b.accel_I - a.accel_I);
  m.t_ns = t_ns;
  return m;
}

/// One LiDAR return in the LiDAR frame L, at its own firing time.
struct LidarPoint {
  Eigen::Vector3f p_L = Eigen::Vector3f::Zero();  ///< metres, in L at the firing time
  float intensity = 0.0f;                         ///< as the driver reports it (unit-less)
  int32_t dt_ns = 0;   ///< firing time minus the scan's reference stamp, ns
  uint16_t ring = 0;   ///< beam index (from the ring/channel field, else the row)
  uint16_t column = 0; ///< column of an organized cloud, else 0
};

/// Counts of returns dropped while decoding one scan, by reason.
struct ScanDropCounts {
  int64_t non_finite = 0;       ///< NaN or Inf coordinates
  int64_t zero_range = 0;       ///< (0, 0, 0): no return on that ray
  int64_t time_out_of_scan = 0; ///< per-point time more than 1 s from the stamp
  int64_t Total() const { return non_finite + zero_range + time_out_of_scan; }
};

/// One LiDAR scan (sweep). Points keep their own firing times: nothing is
/// motion-compensated at this stage.
struct LidarScan {
  int64_t stamp_ns = 0;          ///< reference time of the scan (header stamp)
  std::string frame_id;
  uint32_t width = 0;            ///< of the source cloud (columns if organized)
  uint32_t height = 0;           ///< of the source cloud (rings if organized, else 1)
  std::vector<LidarPoint> points;
  ScanDropCounts dropped;
};

/// A camera message as it was recorded: the payload is not decoded here, so
/// that readers stay cheap and decoding can run in parallel (DecodeImage in
/// lvicalib/io/image_decode.h).
struct ImageMessage {
  int64_t stamp_ns = 0;  ///< header stamp (exposure time as the driver sets it)
  std::string topic;
  std::string frame_id;
  bool compressed = false;    ///< sensor_msgs/CompressedImage
  std::string encoding;       ///< Image: "mono8", "bgr8", ...; CompressedImage: its `format`
  uint32_t width = 0;         ///< Image only; 0 for compressed (known after decoding)
  uint32_t height = 0;
  uint32_t step = 0;          ///< bytes per row, Image only
  bool is_bigendian = false;  ///< Image only, for 16-bit encodings
  std::vector<uint8_t> data;
};

/// A decoded image: 8-bit or 16-bit, 1 channel (gray) or 3 channels (B, G, R
/// interleaved), rows packed without padding. (io/png_decoder.h may also
/// give 4, B, G, R, A; DecodeImage never does.)
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;        ///< 1 or 3 (4 from DecodePng only)
  int bytes_per_channel = 0;  ///< 1 or 2 (native endianness)
  std::vector<uint8_t> data;
  bool empty() const { return width == 0 || height == 0; }
};

}  // namespace lvicalib
