// Writing a recording in one of the formats lvicalib reads (the simulator,
// tests, tools): a ROS 1 bag (io/bag_writer.h) or a ROS 2 bag in sqlite3
// storage (io/rosbag2.h), behind one interface.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lvicalib/io/bag_writer.h"
#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

enum class RecordingFormat { kRos1, kSqlite3, kMcap };
/// "ros1", "sqlite3" or "mcap"; the error lists them.
StatusOr<RecordingFormat> ParseRecordingFormat(const std::string& name);
std::string RecordingFormatName(RecordingFormat f);

class RecordingWriter {
 public:
  virtual ~RecordingWriter() = default;
  virtual Status WriteImu(const std::string& topic, const std::string& frame_id, const ImuSample& s) = 0;
  virtual Status WriteCloud(const std::string& topic, const std::string& frame_id, int64_t stamp_ns,
                            const CloudLayout& layout, const std::vector<uint8_t>& data) = 0;
  virtual Status WriteImage(const ImageMessage& msg) = 0;
  virtual Status Close() = 0;
};

/// kRos1: the bag file `path`, written at `write_path`. kMcap: the MCAP
/// file `path`, written at `write_path`, its chunks compressed as
/// `compression` says (kNone: none, kLz4: lz4, kBz2: zstd, MCAP having no
/// bz2), in chunks of about `mcap_chunk_bytes`. kSqlite3: the
/// rosbag2 folder `path` (its metadata.yaml written on Close), its database
/// written at `write_path` (Rosbag2Writer::DatabaseName in the folder once
/// renamed). The caller renames `write_path` into place after Close.
StatusOr<std::unique_ptr<RecordingWriter>> CreateRecordingWriter(RecordingFormat format, const std::string& path,
                                                                 const std::string& write_path,
                                                                 BagCompression compression,
                                                                 size_t mcap_chunk_bytes = 4 << 20);

}  // namespace lvicalib
