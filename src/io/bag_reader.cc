// ROS1 bag input through Debian's librosbag-storage (no ROS runtime).
#include <sys/stat.h>

#include <cstring>
#include <map>
#include <optional>

#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <rosbag/view.h>
#include <boost/make_shared.hpp>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include "lvicalib/io/sensor_source.h"
#include "lvicalib/time.h"
#include "lvicalib/logging.h"
#include "bag_record_check.h"
#include "stream_common.h"

namespace lvicalib {
namespace {

int64_t StampNs(const ros::Time& t) {
  return static_cast<int64_t>(t.sec) * kNsPerSecond + static_cast<int64_t>(t.nsec);
}

CloudLayout LayoutOf(const sensor_msgs::PointCloud2& msg) {
  CloudLayout layout;
  layout.width = msg.width;
  layout.height = msg.height;
  layout.point_step = msg.point_step;
  layout.row_step = msg.row_step;
  layout.is_bigendian = msg.is_bigendian;
  layout.fields.reserve(msg.fields.size());
  for (const auto& f : msg.fields) {
    layout.fields.push_back(PointFieldDesc{f.name, f.offset, f.datatype, f.count});
  }
  return layout;
}

// The serialized layout of the four message types read, walked with every
// length prefix checked against the bytes that remain. ROS's own
// deserializer sizes a string or array from its prefix before it checks
// the stream (the outside probe: a PointCloud2 data length of 0xF0000000
// allocated and zeroed 3.75 GB before "Buffer Overrun"); this walk refuses
// such a message first.
class SerializedWalk {
 public:
  SerializedWalk(const uint8_t* data, size_t size) : p_(data), n_(size) {}
  bool Skip(size_t bytes) {
    if (!ok_ || bytes > n_ - at_) return Fail("needs " + std::to_string(bytes) + " more bytes");
    at_ += bytes;
    return true;
  }
  bool U32(uint32_t* v) {
    if (!ok_ || 4 > n_ - at_) return Fail("ends inside a 4-byte field");
    std::memcpy(v, p_ + at_, 4);  // ROS1 serialization is little-endian, as this host
    at_ += 4;
    return true;
  }
  // A string or uint8[]: a 32-bit length, then that many bytes.
  bool Bytes(const char* what) {
    uint32_t len = 0;
    if (!U32(&len)) return false;
    if (len > n_ - at_) {
      return Fail(std::string(what) + " length " + std::to_string(len) + " exceeds the " +
                  std::to_string(n_ - at_) + " bytes left in the message");
    }
    at_ += len;
    return true;
  }
  bool Header() { return Skip(12) && Bytes("header.frame_id"); }
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }

 private:
  bool Fail(const std::string& why) {
    if (ok_) error_ = why + " (at byte " + std::to_string(at_) + " of " + std::to_string(n_) + ")";
    ok_ = false;
    return false;
  }
  const uint8_t* p_;
  size_t n_;
  size_t at_ = 0;
  bool ok_ = true;
  std::string error_;
};

bool WalkMessage(SerializedWalk& w, const sensor_msgs::Imu*) {
  // orientation (4), three 3x3 covariances and two vectors, float64.
  return w.Header() && w.Skip(8 * (4 + 9 + 3 + 9 + 3 + 9));
}
bool WalkMessage(SerializedWalk& w, const sensor_msgs::PointCloud2*) {
  uint32_t fields = 0;
  if (!(w.Header() && w.Skip(8) && w.U32(&fields))) return false;
  for (uint32_t i = 0; i < fields && w.ok(); ++i) {
    w.Bytes("fields[].name") && w.Skip(4 + 1 + 4);
  }
  return w.ok() && w.Skip(1 + 4 + 4) && w.Bytes("data") && w.Skip(1);
}
bool WalkMessage(SerializedWalk& w, const sensor_msgs::Image*) {
  return w.Header() && w.Skip(8) && w.Bytes("encoding") && w.Skip(1 + 4) && w.Bytes("data");
}
bool WalkMessage(SerializedWalk& w, const sensor_msgs::CompressedImage*) {
  return w.Header() && w.Bytes("format") && w.Bytes("data");
}

// A message of one topic deserialised; a message that cannot be (a short or
// corrupt payload, a length prefix past its end) is that message's failure,
// with the reason in *why, not the whole read's. `buffer` is reused from
// message to message.
template <typename T>
boost::shared_ptr<T> Instantiate(const rosbag::MessageInstance& m, std::vector<uint8_t>* buffer,
                                 std::string* why) {
  if (!m.isType<T>()) {
    *why = " (the message is a " + m.getDataType() + ")";
    return nullptr;
  }
  try {
    buffer->resize(m.size());
    ros::serialization::OStream out(buffer->data(), static_cast<uint32_t>(buffer->size()));
    m.write(out);
    SerializedWalk walk(buffer->data(), buffer->size());
    if (!WalkMessage(walk, static_cast<const T*>(nullptr))) {
      *why = " (" + walk.error() + ")";
      return nullptr;
    }
    auto msg = boost::make_shared<T>();
    ros::serialization::IStream in(buffer->data(), static_cast<uint32_t>(buffer->size()));
    ros::serialization::deserialize(in, *msg);
    return msg;
  } catch (const std::exception& e) {
    *why = std::string(" (") + e.what() + ")";
    return nullptr;
  }
}

class BagSource final : public SensorSource {
 public:
  BagSource(std::string path, std::unique_ptr<rosbag::Bag> bag, std::vector<TopicInfo> topics)
      : path_(std::move(path)), bag_(std::move(bag)), topics_(std::move(topics)) {}

  const std::string& path() const override { return path_; }
  std::vector<TopicInfo> Topics() const override { return topics_; }

  Status Read(const StreamRequest& request,
              const StreamHandlers& handlers,
              StreamReport* report) override;

 private:
  std::string TypeOf(const std::string& topic) const {
    const TopicInfo* t = FindTopic(topics_, topic);
    return t ? t->type : "";
  }
  int64_t CountOf(const std::string& topic) const {
    const TopicInfo* t = FindTopic(topics_, topic);
    return t ? t->message_count : 0;
  }

  std::string path_;
  std::unique_ptr<rosbag::Bag> bag_;
  std::vector<TopicInfo> topics_;
};

Status BagSource::Read(const StreamRequest& request,
                       const StreamHandlers& handlers,
                       StreamReport* report) {
  StreamReport local_report;
  if (report == nullptr) {
    report = &local_report;
  }
  *report = StreamReport{};
  internal::TopicGate gate(report, request.end_ns, request.start_ns);

  enum class Kind { kImu, kCloud, kImage, kCompressed };
  std::map<std::string, std::pair<Kind, size_t>> wanted;
  if (!request.imu_topic.empty()) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, request.imu_topic, {kImuType}));
    wanted[request.imu_topic] = {Kind::kImu,
                                 gate.Add(request.imu_topic, kImuType, CountOf(request.imu_topic))};
  }
  if (!request.lidar_topic.empty()) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, request.lidar_topic, {kPointCloud2Type}));
    wanted[request.lidar_topic] = {
        Kind::kCloud,
        gate.Add(request.lidar_topic, kPointCloud2Type, CountOf(request.lidar_topic))};
  }
  for (const auto& cam : request.camera_topics) {
    LVICALIB_RETURN_IF_ERROR(
        CheckTopic(topics_, path_, cam, {kImageType, kCompressedImageType}));
    const std::string type = TypeOf(cam);
    wanted[cam] = {type == kImageType ? Kind::kImage : Kind::kCompressed,
                   gate.Add(cam, type, CountOf(cam))};
  }
  if (wanted.empty()) {
    return Status::Ok();
  }
  std::vector<std::string> topic_list;
  for (const auto& [name, kind] : wanted) {
    topic_list.push_back(name);
  }

  std::optional<PointCloudDecoder> decoder;
  std::vector<uint8_t> buffer;  // one message's serialized bytes, reused
  try {
    ros::Time end = ros::TIME_MAX;
    if (request.end_ns < INT64_MAX - 2000000000LL) {
      end.fromNSec(static_cast<uint64_t>(std::max<int64_t>(0, request.end_ns + 1000000000LL)));
    }
    ros::Time start = ros::TIME_MIN;
    if (request.start_ns > 1000000000LL) start.fromNSec(static_cast<uint64_t>(request.start_ns - 1000000000LL));
    rosbag::View view(*bag_, rosbag::TopicQuery(topic_list), start, end);
    for (const rosbag::MessageInstance& m : view) {
      const auto it = wanted.find(m.getTopic());
      if (it == wanted.end()) {
        continue;
      }
      const auto [kind, index] = it->second;
      std::string why;  // the decoder's reason when a message cannot be read
      switch (kind) {
        case Kind::kImu: {
          auto msg = Instantiate<sensor_msgs::Imu>(m, &buffer, &why);
          if (msg == nullptr) {
            gate.Fail(index, "message at bag time " + std::to_string(m.getTime().toNSec()) +
                             " ns could not be read as sensor_msgs/Imu" + why);
            break;
          }
          ImuSample s;
          s.t_ns = StampNs(msg->header.stamp);
          s.omega_I = Eigen::Vector3d(
              msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z);
          s.accel_I = Eigen::Vector3d(msg->linear_acceleration.x,
                                      msg->linear_acceleration.y,
                                      msg->linear_acceleration.z);
          if (!s.omega_I.allFinite() || !s.accel_I.allFinite()) {
            gate.Fail(index, "IMU sample at " + std::to_string(s.t_ns) + " ns has NaN/Inf values");
            break;
          }
          if (gate.Admit(index, s.t_ns)) {
            gate.NoteFrame(index, msg->header.frame_id);
            if (handlers.on_imu) handlers.on_imu(s);
          }
          break;
        }
        case Kind::kCloud: {
          auto msg = Instantiate<sensor_msgs::PointCloud2>(m, &buffer, &why);
          if (msg == nullptr) {
            gate.Fail(index, "message at bag time " + std::to_string(m.getTime().toNSec()) +
                             " ns could not be read as sensor_msgs/PointCloud2" + why);
            break;
          }
          const int64_t stamp = StampNs(msg->header.stamp);
          const CloudLayout layout = LayoutOf(*msg);
          if (!decoder || !decoder->MatchesLayout(layout)) {
            auto created = PointCloudDecoder::Create(layout, request.lidar_time);
            if (!created.ok()) {
              // A layout the decoder cannot read will not get better with
              // the next message: stop with a structural error.
              return Status::Error(path_ + ": topic '" + m.getTopic() + "' at stamp " +
                                   std::to_string(stamp) + " ns: " + created.status().message() +
                                   " [layout: " + layout.Describe() + "]");
            }
            if (!decoder) {
              report->lidar_time_used = created->time_spec();
              report->lidar_layout = layout.Describe();
              LOG(INFO) << "'" << m.getTopic() << "': per-point time "
                        << created->time_spec().Describe()
                        << (request.lidar_time.IsAuto() ? " (auto-detected)" : " (configured)");
            }
            decoder = std::move(created).value();
          }
          if (!gate.Admit(index, stamp)) {
            break;
          }
          LidarScan scan;
          scan.frame_id = msg->header.frame_id;
          const Status st = decoder->Decode(msg->data.data(),
                                            msg->data.size(),
                                            msg->width,
                                            msg->height,
                                            msg->row_step,
                                            stamp,
                                            &scan);
          if (!st.ok()) {
            --report->topics[index].delivered;
            gate.Fail(index, "cloud at " + std::to_string(stamp) + " ns: " + st.message());
            break;
          }
          gate.NoteFrame(index, scan.frame_id);
          if (handlers.on_scan) {
            handlers.on_scan(std::move(scan));
          }
          break;
        }
        case Kind::kImage:
        case Kind::kCompressed: {
          ImageMessage out;
          out.topic = m.getTopic();
          if (kind == Kind::kImage) {
            auto msg = Instantiate<sensor_msgs::Image>(m, &buffer, &why);
            if (msg == nullptr) {
              gate.Fail(index, "message at bag time " + std::to_string(m.getTime().toNSec()) +
                             " ns could not be read as sensor_msgs/Image" + why);
              break;
            }
            out.stamp_ns = StampNs(msg->header.stamp);
            out.frame_id = msg->header.frame_id;
            out.encoding = msg->encoding;
            out.width = msg->width;
            out.height = msg->height;
            out.step = msg->step;
            out.is_bigendian = msg->is_bigendian;
            if (request.image_payloads) {
              out.data = std::move(msg->data);
            }
          } else {
            auto msg = Instantiate<sensor_msgs::CompressedImage>(m, &buffer, &why);
            if (msg == nullptr) {
              gate.Fail(index, "message at bag time " + std::to_string(m.getTime().toNSec()) +
                             " ns could not be read as sensor_msgs/CompressedImage" + why);
              break;
            }
            out.stamp_ns = StampNs(msg->header.stamp);
            out.frame_id = msg->header.frame_id;
            out.compressed = true;
            out.encoding = msg->format;
            if (request.image_payloads) {
              out.data = std::move(msg->data);
            }
          }
          if (gate.Admit(index, out.stamp_ns)) {
            gate.NoteFrame(index, out.frame_id);
            if (handlers.on_image) handlers.on_image(std::move(out));
          }
          break;
        }
      }
    }
  } catch (const rosbag::BagException& e) {
    return Status::Error(path_ + ": error while reading the bag (truncated or corrupt?): " +
                         e.what());
  } catch (const std::exception& e) {
    return Status::Error(path_ + ": error while reading the bag: " + e.what());
  }
  return gate.CheckEveryTopicDelivered(path_);
}

}  // namespace

StatusOr<std::unique_ptr<SensorSource>> OpenBag(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) {
    return Status::Error(path + ": no such file");
  }
  if (!S_ISREG(st.st_mode)) {
    return Status::Error(path + ": not a regular file (a ROS1 .bag is expected)");
  }
  LVICALIB_RETURN_IF_ERROR(internal::CheckBagRecords(path));
  auto bag = std::make_unique<rosbag::Bag>();
  std::vector<TopicInfo> topics;
  try {
    bag->open(path, rosbag::bagmode::Read);
    rosbag::View all(*bag);
    std::map<std::string, TopicInfo> by_topic;
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      TopicInfo& t = by_topic[c->topic];
      if (!t.name.empty() && t.type != c->datatype) {
        return Status::Error(path + ": topic '" + c->topic + "' carries two message types, " +
                             t.type + " and " + c->datatype);
      }
      t.name = c->topic;
      t.type = c->datatype;
    }
    for (auto& [name, info] : by_topic) {
      rosbag::View one(*bag, rosbag::TopicQuery(name));
      info.message_count = static_cast<int64_t>(one.size());
      topics.push_back(info);
    }
  } catch (const rosbag::BagUnindexedException& e) {
    return Status::Error(path + ": the bag has no index (truncated, or still being recorded); "
                         "`rosbag reindex` may recover it: " + std::string(e.what()));
  } catch (const rosbag::BagException& e) {
    return Status::Error(path + ": not a readable ROS1 bag (" + std::string(e.what()) + ")");
  } catch (const std::exception& e) {
    return Status::Error(path + ": not a readable ROS1 bag (" + std::string(e.what()) + ")");
  }
  return std::unique_ptr<SensorSource>(
      std::make_unique<BagSource>(path, std::move(bag), std::move(topics)));
}

}  // namespace lvicalib
