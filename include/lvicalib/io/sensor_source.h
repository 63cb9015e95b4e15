// Streamed, time-ordered reading of a recording (ROS1 bag or folder) into the
// project's data model. Readers never hold the whole recording in memory:
// messages are handed to callbacks one at a time.
//
// Guarantees to the callbacks, per topic: header stamps strictly increase.
// A message whose stamp is not after the previous one on its topic is
// dropped and counted (non_monotonic); a message that cannot be decoded is
// dropped and counted (decode_failures) with the first reasons kept.
// Structural problems (missing topic, wrong message type, a cloud layout
// without x/y/z or time) fail the whole read with a message naming them.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

inline constexpr char kImuType[] = "sensor_msgs/Imu";
inline constexpr char kPointCloud2Type[] = "sensor_msgs/PointCloud2";
inline constexpr char kImageType[] = "sensor_msgs/Image";
inline constexpr char kCompressedImageType[] = "sensor_msgs/CompressedImage";

/// A ROS 2 type name in the ROS 1 form the readers check against:
/// "sensor_msgs/msg/Imu" -> "sensor_msgs/Imu"; a ROS 1 name unchanged.
std::string Ros1TypeName(const std::string& type);
/// Whether a recorded type (ROS 1 or ROS 2 form) is `ros1_type`.
inline bool IsRosType(const std::string& recorded, const char* ros1_type) {
  return recorded == ros1_type || Ros1TypeName(recorded) == ros1_type;
}

struct TopicInfo {
  std::string name;
  /// The message type as the recording names it: "sensor_msgs/Imu" in a
  /// ROS 1 bag, "sensor_msgs/msg/Imu" in a ROS 2 bag (IsRosType compares).
  std::string type;
  int64_t message_count = 0;
};

/// What to read. Empty topics are not read.
struct StreamRequest {
  std::string imu_topic;
  std::string lidar_topic;
  std::vector<std::string> camera_topics;
  /// Per-point time of the clouds; auto-detected by default.
  TimeFieldSpec lidar_time;
  /// When false, ImageMessage::data is left empty (summaries that only need
  /// sizes and encodings read much faster).
  bool image_payloads = true;
  /// Stop after this header stamp (ns): messages stamped later are not
  /// delivered, and a bag stops reading one second of record time past it.
  int64_t end_ns = INT64_MAX;
  /// Start at this header stamp (ns): messages stamped earlier are not
  /// delivered, and a bag starts reading one second of record time before
  /// it (its index finds the chunks; the report's overlays read a second
  /// or two of a recording this way).
  int64_t start_ns = INT64_MIN;
};

struct StreamHandlers {
  std::function<void(const ImuSample&)> on_imu;
  std::function<void(LidarScan&&)> on_scan;
  std::function<void(ImageMessage&&)> on_image;
};

/// What happened to one topic during a read.
struct TopicReadStats {
  std::string topic;
  std::string type;
  int64_t messages = 0;        ///< seen in the recording
  int64_t delivered = 0;       ///< handed to the callback
  int64_t non_monotonic = 0;   ///< dropped: stamp not after the previous one
  int64_t decode_failures = 0; ///< dropped: payload could not be decoded
  std::vector<std::string> first_errors;  ///< up to 5 decode error messages
  /// header.frame_id of the first message delivered ("" : none delivered,
  /// or the format has no frame ids, like the folder format).
  std::string frame_id;
};

struct StreamReport {
  std::vector<TopicReadStats> topics;
  /// The per-point time convention used for the LiDAR topic, as decided
  /// from the first cloud (auto-detected or configured).
  TimeFieldSpec lidar_time_used;
  std::string lidar_layout;  ///< CloudLayout::Describe() of the first cloud
  TopicReadStats* Find(const std::string& topic);
};

class SensorSource {
 public:
  virtual ~SensorSource() = default;
  /// The path the source was opened from.
  virtual const std::string& path() const = 0;
  /// Every topic of the recording with its type and message count.
  virtual std::vector<TopicInfo> Topics() const = 0;
  /// Streams the requested topics in time order (bag: record time order)
  /// to the handlers. Fails before calling any handler when a requested
  /// topic is missing or has the wrong type.
  virtual Status Read(const StreamRequest& request,
                      const StreamHandlers& handlers,
                      StreamReport* report) = 0;
};

/// The topic named `name`, or nullptr.
const TopicInfo* FindTopic(const std::vector<TopicInfo>& topics, const std::string& name);

/// Opens a ROS1 bag file.
StatusOr<std::unique_ptr<SensorSource>> OpenBag(const std::string& path);
/// Opens a folder in the plain format of docs/folder_format.md.
StatusOr<std::unique_ptr<SensorSource>> OpenFolder(const std::string& path);
/// A directory opens as a folder, anything else as a bag.
StatusOr<std::unique_ptr<SensorSource>> OpenRecording(const std::string& path);

/// The camera topic to read for a camchain `rostopic`: the topic itself when
/// it exists as Image or CompressedImage, else its "/compressed" sibling.
/// Fails, listing the image topics present, when neither exists.
StatusOr<std::string> ResolveCameraTopic(const std::vector<TopicInfo>& topics,
                                         const std::string& rostopic);

/// Checks that `topic` exists with type `expected_type`; the error names the
/// file, the topic, the expected and the found type (or the topics present).
Status CheckTopic(const std::vector<TopicInfo>& topics,
                  const std::string& source_path,
                  const std::string& topic,
                  const std::vector<std::string>& expected_types);

}  // namespace lvicalib
