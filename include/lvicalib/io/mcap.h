// MCAP files (the ROS 2 default storage since Iron; mcap.dev/spec), read as
// a SensorSource and written with the project's data model (the simulator,
// tests). A small implementation of the specification, for there is no
// Debian package of an MCAP reader:
//   <magic><Header><data section>[<summary section>][<summary offsets>]<Footer><magic>
// with every record <opcode u8><length u64><body>, little-endian, strings and
// byte arrays prefixed by a u32 length, maps by a u32 byte length.
//
// Reading uses the summary when the footer points to one (channels, schemas,
// chunk indexes, statistics: topics and counts without reading the data)
// and otherwise, or when the summary is damaged, one linear scan of the data
// section. Chunks are decompressed (zstd, lz4 frames, or none) and their CRC
// checked; a file cut short (a recording that did not finish) is read up to
// its last whole record, with a warning. Messages are CDR
// (io/ros2_messages.h); within a chunk they are delivered in log-time order.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/io/sensor_source.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

/// A file that starts with MCAP's magic (0x89 "MCAP0\r\n").
bool IsMcap(const std::string& path);
/// A bare .mcap file. Fails naming the file and the cause: no magic, a
/// header that is not one, a channel whose encoding is not cdr, a topic with
/// two types.
StatusOr<std::unique_ptr<SensorSource>> OpenMcap(const std::string& path);

enum class McapCompression { kNone, kZstd, kLz4 };

/// Writes an MCAP file with the ros2 profile: CDR messages in chunks of
/// about `chunk_bytes` (a larger message takes a chunk of its own), each
/// followed by its message indexes, then the summary (schemas, channels,
/// statistics, chunk indexes) and the footer, with every CRC filled in.
class McapWriter {
 public:
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  static StatusOr<std::unique_ptr<McapWriter>> Create(const std::string& path, McapCompression compression,
                                                      size_t chunk_bytes = 4 << 20);

  Status WriteImu(const std::string& topic, const std::string& frame_id, const ImuSample& s);
  Status WriteCloud(const std::string& topic, const std::string& frame_id, int64_t stamp_ns,
                    const CloudLayout& layout, const std::vector<uint8_t>& data);
  Status WriteImage(const ImageMessage& msg);
  /// Writes the last chunk, the summary and the footer; the file is a
  /// complete MCAP only after this.
  Status Close();

 private:
  struct Impl;
  explicit McapWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvicalib
