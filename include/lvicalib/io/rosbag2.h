// ROS 2 bags (rosbag2) in sqlite3 storage: reading them as a SensorSource,
// and writing them with the project's data model (the simulator, tests).
// The messages are CDR (io/ros2_messages.h).
//
// A bag is a folder with metadata.yaml and the .db3 files it lists, or a
// single .db3 (recognised by SQLite's file header, not by its name).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/io/sensor_source.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

/// A folder with metadata.yaml, or a file that starts with SQLite's header.
bool IsRosbag2(const std::string& path);
/// Fails naming the file and the cause: metadata.yaml unreadable or of
/// another storage or compressed, a listed file missing or not SQLite, no
/// topics or messages table, a topic with two types.
StatusOr<std::unique_ptr<SensorSource>> OpenRosbag2(const std::string& path);

/// Writes a rosbag2 folder: <folder>/metadata.yaml and
/// <folder>/<basename>_0.db3, rosbag2's sqlite3 schema (topics, messages,
/// a timestamp index), messages in CDR with their header stamp as the
/// receive time.
class Rosbag2Writer {
 public:
  ~Rosbag2Writer();
  Rosbag2Writer(const Rosbag2Writer&) = delete;
  Rosbag2Writer& operator=(const Rosbag2Writer&) = delete;

  /// Creates `folder` if missing. The database is <folder>/<basename>_0.db3,
  /// written at `db_write_path` when given (a temporary name the caller
  /// renames into place after Close), else there.
  static StatusOr<std::unique_ptr<Rosbag2Writer>> Create(const std::string& folder,
                                                         const std::string& db_write_path = "");
  /// <basename of folder>_0.db3: the database's name in the folder.
  static std::string DatabaseName(const std::string& folder);

  Status WriteImu(const std::string& topic, const std::string& frame_id, const ImuSample& s);
  Status WriteCloud(const std::string& topic, const std::string& frame_id, int64_t stamp_ns,
                    const CloudLayout& layout, const std::vector<uint8_t>& data);
  /// sensor_msgs/msg/Image, or CompressedImage when msg.compressed.
  Status WriteImage(const ImageMessage& msg);
  /// Commits the messages and writes metadata.yaml; the bag is complete
  /// only after this.
  Status Close();

 private:
  struct Impl;
  explicit Rosbag2Writer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvicalib
