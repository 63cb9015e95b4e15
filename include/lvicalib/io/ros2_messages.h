// ROS 2 messages in their CDR serialization (XCDR1, the encoding of
// rosbag2's sqlite3 and MCAP storage with serialization_format "cdr"), to
// and from the project's data model: sensor_msgs/msg/Imu, Image,
// CompressedImage and PointCloud2, each with its std_msgs/msg/Header.
//
// A serialized message starts with a 4-byte encapsulation header
// {0x00, 0x00 big-endian | 0x01 little-endian, options (2 bytes)}; every
// primitive after it is aligned to its size (at most 8) from the end of that
// header; a string is a uint32 length counting its NUL, the bytes and the
// NUL; a sequence a uint32 count and its elements. builtin_interfaces/Time
// is {int32 sec, uint32 nanosec}.
//
// Decoding never reads past the buffer: a truncated or inconsistent message
// is an error naming the field and the byte offset.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib::ros2 {

inline constexpr char kImuType[] = "sensor_msgs/msg/Imu";
inline constexpr char kPointCloud2Type[] = "sensor_msgs/msg/PointCloud2";
inline constexpr char kImageType[] = "sensor_msgs/msg/Image";
inline constexpr char kCompressedImageType[] = "sensor_msgs/msg/CompressedImage";

struct Header {
  int64_t stamp_ns = 0;
  std::string frame_id;
};

Status DecodeImu(const uint8_t* data, size_t size, ImuSample* out, Header* header);
/// PointCloud2: its layout and point bytes (decoded by PointCloudDecoder).
Status DecodePointCloud2(const uint8_t* data, size_t size, RawCloud* out, Header* header);
/// The same without copying the points: `points` points into `data`.
Status DecodePointCloud2(const uint8_t* data, size_t size, CloudLayout* layout, const uint8_t** points,
                         size_t* points_size, Header* header);
/// Image or CompressedImage into an ImageMessage (payload not decoded).
Status DecodeImage(const uint8_t* data, size_t size, ImageMessage* out);
Status DecodeCompressedImage(const uint8_t* data, size_t size, ImageMessage* out);

/// Little-endian CDR, as ROS 2 on x86 and ARM writes it.
std::vector<uint8_t> EncodeImu(const Header& header, const ImuSample& s);
std::vector<uint8_t> EncodePointCloud2(const Header& header, const CloudLayout& layout,
                                       const std::vector<uint8_t>& points);
/// Image when !msg.compressed, else CompressedImage (msg.encoding is then
/// its `format`).
std::vector<uint8_t> EncodeImage(const ImageMessage& msg);

}  // namespace lvicalib::ros2
