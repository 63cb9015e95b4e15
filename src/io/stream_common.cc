#include "stream_common.h"

#include <sys/stat.h>

#include <algorithm>

#include "lvicalib/io/mcap.h"
#include "lvicalib/io/rosbag2.h"
#include "lvicalib/logging.h"

namespace lvicalib {

TopicReadStats* StreamReport::Find(const std::string& topic) {
  for (auto& t : topics) {
    if (t.topic == topic) {
      return &t;
    }
  }
  return nullptr;
}

namespace internal {

Status CheckRegularFile(const std::string& path, const std::string& what) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return Status::Error(path + ": no such " + what);
  if (S_ISDIR(st.st_mode)) return Status::Error(path + ": is a folder, not a " + what);
  if (!S_ISREG(st.st_mode)) return Status::Error(path + ": is not a regular file (a FIFO, socket or device)");
  return Status::Ok();
}

size_t TopicGate::Add(const std::string& topic, const std::string& type, int64_t messages) {
  TopicReadStats s;
  s.topic = topic;
  s.type = type;
  s.messages = messages;
  report_->topics.push_back(std::move(s));
  return report_->topics.size() - 1;
}

bool TopicGate::Admit(size_t index, int64_t t_ns) {
  TopicReadStats* stats = &report_->topics[index];
  if (t_ns > end_ns_ || t_ns < start_ns_) return false;
  auto it = last_stamp_ns_.find(index);
  if (it != last_stamp_ns_.end() && t_ns <= it->second) {
    ++stats->non_monotonic;
    if (stats->non_monotonic <= 5) {
      LOG(WARNING) << "'" << stats->topic << "': stamp " << t_ns << " ns is not after the previous "
                   << it->second << " ns (" << (t_ns - it->second) * 1e-6
                   << " ms); message dropped";
    }
    return false;
  }
  last_stamp_ns_[index] = t_ns;
  ++stats->delivered;
  return true;
}

void TopicGate::Fail(size_t index, const std::string& message) {
  TopicReadStats* stats = &report_->topics[index];
  ++stats->decode_failures;
  if (stats->first_errors.size() < 5) {
    stats->first_errors.push_back(message);
    LOG(WARNING) << "'" << stats->topic << "': " << message << "; message dropped";
  }
}

Status TopicGate::CheckEveryTopicDelivered(const std::string& path) const {
  for (const TopicReadStats& t : report_->topics) {
    if (t.delivered > 0 || t.decode_failures + t.non_monotonic == 0) continue;
    std::string why = path + ": topic '" + t.topic + "': none of its messages could be used (" +
                      std::to_string(t.decode_failures) + " undecodable, " +
                      std::to_string(t.non_monotonic) + " with a stamp not after the previous one)";
    if (!t.first_errors.empty()) why += "; the first: " + t.first_errors.front();
    return Status::Error(why);
  }
  return Status::Ok();
}

}  // namespace internal

const TopicInfo* FindTopic(const std::vector<TopicInfo>& topics, const std::string& name) {
  for (const auto& t : topics) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

Status CheckTopic(const std::vector<TopicInfo>& topics,
                  const std::string& source_path,
                  const std::string& topic,
                  const std::vector<std::string>& expected_types) {
  std::string expected;
  for (const auto& t : expected_types) {
    expected += (expected.empty() ? "" : " or ") + t;
  }
  for (const auto& t : topics) {
    if (t.name != topic) {
      continue;
    }
    if (std::none_of(expected_types.begin(), expected_types.end(),
                     [&](const std::string& e) { return IsRosType(t.type, e.c_str()); })) {
      return Status::Error(source_path + ": topic '" + topic + "' has type " + t.type +
                           ", expected " + expected);
    }
    return Status::Ok();
  }
  std::string present;
  for (const auto& t : topics) {
    present += (present.empty() ? "" : ", ") + t.name + " (" + t.type + ")";
  }
  return Status::Error(source_path + ": topic '" + topic + "' (" + expected +
                       ") is not in the recording; topics present: " +
                       (present.empty() ? "none" : present));
}

std::string Ros1TypeName(const std::string& t) {
  const size_t p = t.find("/msg/");
  return p == std::string::npos ? t : t.substr(0, p) + "/" + t.substr(p + 5);
}

StatusOr<std::string> ResolveCameraTopic(const std::vector<TopicInfo>& topics,
                                         const std::string& rostopic) {
  auto type_of = [&](const std::string& name) -> std::string {
    const TopicInfo* t = FindTopic(topics, name);
    return t ? t->type : "";
  };
  const std::string type = type_of(rostopic);
  if (IsRosType(type, kImageType) || IsRosType(type, kCompressedImageType)) {
    return rostopic;
  }
  if (IsRosType(type_of(rostopic + "/compressed"), kCompressedImageType)) {
    return rostopic + "/compressed";
  }
  std::string images;
  for (const auto& t : topics) {
    if (IsRosType(t.type, kImageType) || IsRosType(t.type, kCompressedImageType)) {
      images += (images.empty() ? "" : ", ") + t.name + " (" + t.type + ")";
    }
  }
  if (!type.empty()) {
    return Status::Error("camera topic '" + rostopic + "' has type " + type +
                         ", expected sensor_msgs/Image or sensor_msgs/CompressedImage");
  }
  return Status::Error("camera topic '" + rostopic + "' (nor '" + rostopic +
                       "/compressed') is not in the recording; image topics present: " +
                       (images.empty() ? "none" : images));
}

StatusOr<std::unique_ptr<SensorSource>> OpenRecording(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) {
    return Status::Error(path + ": no such file or directory");
  }
  // By content, not by name: a rosbag2 folder has metadata.yaml, a .db3
  // starts with SQLite's header; any other folder is the folder format and
  // any other file a ROS 1 bag (OpenBag checks its header).
  if (IsRosbag2(path)) return OpenRosbag2(path);
  if (IsMcap(path)) return OpenMcap(path);
  if (S_ISDIR(st.st_mode)) {
    return OpenFolder(path);
  }
  return OpenBag(path);
}

}  // namespace lvicalib
