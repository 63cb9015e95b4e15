// Writing ROS1 bags with the project's data model (simulator, tests, tools).
// Messages are recorded with their header stamp as the bag time.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

enum class BagCompression { kNone, kLz4, kBz2 };

class BagWriter {
 public:
  ~BagWriter();
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  /// Creates (truncates) `path`.
  static StatusOr<std::unique_ptr<BagWriter>> Create(const std::string& path,
                                                     BagCompression compression);

  Status WriteImu(const std::string& topic, const std::string& frame_id, const ImuSample& s);
  /// A sensor_msgs/PointCloud2 with the given layout (width, height,
  /// point_step, row_step, fields, endianness) and raw point bytes.
  Status WriteCloud(const std::string& topic,
                    const std::string& frame_id,
                    int64_t stamp_ns,
                    const CloudLayout& layout,
                    const std::vector<uint8_t>& data);
  /// sensor_msgs/Image when !msg.compressed, else sensor_msgs/CompressedImage
  /// (msg.encoding is then the `format` field). Topic and stamp from msg.
  Status WriteImage(const ImageMessage& msg);
  /// Writes the index; the bag is unreadable until this is called (or the
  /// writer is destroyed).
  Status Close();

 private:
  struct Impl;
  explicit BagWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvicalib
