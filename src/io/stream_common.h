// Shared by the bag and folder readers (internal to lvicalib_io).
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>

#include "lvicalib/io/sensor_source.h"
#include "lvicalib/status.h"

namespace lvicalib::internal {

/// OK when `path` is a regular file; otherwise an error that says what it is
/// (missing, a folder, a FIFO, socket or device), so that nothing blocks on
/// opening a FIFO and a folder is not read as a file.
Status CheckRegularFile(const std::string& path, const std::string& what = "file");

/// Enforces strictly increasing stamps per topic and keeps the counts of a
/// StreamReport; the first offences are logged.
class TopicGate {
 public:
  explicit TopicGate(StreamReport* report, int64_t end_ns = INT64_MAX, int64_t start_ns = INT64_MIN)
      : report_(report), start_ns_(start_ns), end_ns_(end_ns) {}

  /// Registers a topic to read (creates its stats entry); returns its index.
  size_t Add(const std::string& topic, const std::string& type, int64_t messages);
  /// True if a message of topic `index` stamped `t_ns` may be delivered
  /// (after the previous one of its topic, within the request's start and end).
  bool Admit(size_t index, int64_t t_ns);
  /// Keeps `frame_id` as the topic's frame id if it is the first delivered.
  void NoteFrame(size_t index, const std::string& frame_id) {
    if (stats(index).frame_id.empty()) stats(index).frame_id = frame_id;
  }
  /// Records a decode failure of one message of topic `index`.
  void Fail(size_t index, const std::string& message);
  TopicReadStats& stats(size_t index) { return report_->topics[index]; }
  /// At the end of a read: an error naming `path`, the topic, its counts and
  /// its first error when a topic had messages but every one was dropped as
  /// undecodable or out of order (downstream would see an empty stream and
  /// fail for a wrong reason, or not at all).
  Status CheckEveryTopicDelivered(const std::string& path) const;

 private:
  StreamReport* report_;
  int64_t start_ns_, end_ns_;
  std::unordered_map<size_t, int64_t> last_stamp_ns_;
};

}  // namespace lvicalib::internal
