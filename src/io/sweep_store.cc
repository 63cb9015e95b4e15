#include "lvicalib/io/sweep_store.h"

#include <algorithm>
#include <cstdio>

#include "lvicalib/progress.h"

namespace lvicalib {

namespace {

bool SameTimeField(const TimeFieldSpec& a, const TimeFieldSpec& b) {
  return a.name == b.name && a.unit == b.unit && a.reference == b.reference;
}

/// Bytes a scan takes held: position, time and a one-byte ring per point.
int64_t HeldBytes(const LidarScan& scan) {
  constexpr int64_t kPerPoint = 3 * sizeof(float) + sizeof(int32_t) + sizeof(uint8_t);
  return kPerPoint * static_cast<int64_t>(scan.points.size()) + static_cast<int64_t>(sizeof(LidarScan));
}

}  // namespace

StatusOr<std::unique_ptr<SweepStoreSource>> SweepStoreSource::Load(SensorSource* base, const std::string& topic,
                                                                   const TimeFieldSpec& time,
                                                                   const SweepStoreOptions& options) {
  std::unique_ptr<SweepStoreSource> s(new SweepStoreSource(base, topic, time));
  if (options.max_bytes <= 0) {
    s->not_held_reason_ = "the sweep store is off";
    return s;
  }
  const std::vector<TopicInfo> topics = base->Topics();  // by value: keep it alive
  const TopicInfo* info = FindTopic(topics, topic);
  const int64_t count = info ? info->message_count : 0;
  Progress progress("reading the LiDAR sweeps", count, options.progress && Progress::DefaultEnabled());
  StreamRequest req;
  req.lidar_topic = topic;
  req.lidar_time = time;
  StreamHandlers h;
  bool fits = true;
  int64_t seen = 0;
  h.on_scan = [&](LidarScan&& scan) {
    progress.Update(++seen);
    if (!fits) return;
    const int64_t b = HeldBytes(scan);
    // The first sweep times the topic's count: a recording that cannot fit
    // is known at once, before memory is spent on it.
    if (s->sweeps_.empty() && b * count > options.max_bytes) fits = false;
    if (s->bytes_ + b > options.max_bytes) fits = false;
    if (!fits) {
      char why[160];
      std::snprintf(why, sizeof(why), "%lld sweeps of about %.1f MB would not fit in the store's %.2f GB",
                    static_cast<long long>(count), 1e-6 * b, 1e-9 * options.max_bytes);
      s->not_held_reason_ = why;
      std::vector<Sweep>().swap(s->sweeps_);
      s->bytes_ = s->points_ = 0;
      return;
    }
    s->Hold(std::move(scan));
  };
  const Status st = base->Read(req, h, &s->load_report_);
  progress.Finish();
  LVICALIB_RETURN_IF_ERROR(st);
  s->held_ = fits;  // a store that stopped fitting was emptied at once (above)
  return s;
}

void SweepStoreSource::Hold(LidarScan&& scan) {
  Sweep w;
  w.stamp_ns = scan.stamp_ns;
  w.frame_id = std::move(scan.frame_id);
  w.width = scan.width;
  w.height = scan.height;
  w.dropped = scan.dropped;
  const size_t n = scan.points.size();
  // Reserved and appended, not resized and overwritten: a resize zeroes the
  // arrays first (memset was 8 % of reading a 60 s Ouster-128 topic, perf).
  w.xyz.reserve(3 * n);
  w.dt_ns.reserve(n);
  uint16_t max_ring = 0;
  for (const LidarPoint& p : scan.points) {
    w.xyz.push_back(p.p_L.x());
    w.xyz.push_back(p.p_L.y());
    w.xyz.push_back(p.p_L.z());
    w.dt_ns.push_back(p.dt_ns);
    max_ring = std::max(max_ring, p.ring);
  }
  if (max_ring < 256) {
    w.ring8.reserve(n);
    for (const LidarPoint& p : scan.points) w.ring8.push_back(static_cast<uint8_t>(p.ring));
  } else {
    w.ring16.reserve(n);
    for (const LidarPoint& p : scan.points) w.ring16.push_back(p.ring);
  }
  bytes_ += HeldBytes(scan) + static_cast<int64_t>(n * (w.ring16.empty() ? 0 : 1));
  points_ += static_cast<int64_t>(n);
  sweeps_.push_back(std::move(w));
}

LidarScan SweepStoreSource::Unpack(const Sweep& w) const {
  LidarScan scan;
  scan.stamp_ns = w.stamp_ns;
  scan.frame_id = w.frame_id;
  scan.width = w.width;
  scan.height = w.height;
  scan.dropped = w.dropped;
  const size_t n = w.dt_ns.size();
  scan.points.resize(n);
  for (size_t i = 0; i < n; ++i) {
    LidarPoint& p = scan.points[i];
    p.p_L = Eigen::Vector3f(w.xyz[3 * i], w.xyz[3 * i + 1], w.xyz[3 * i + 2]);
    p.dt_ns = w.dt_ns[i];
    p.ring = w.ring16.empty() ? w.ring8[i] : w.ring16[i];
  }
  return scan;
}

bool SweepStoreSource::Serves(const StreamRequest& r) const {
  return held_ && r.lidar_topic == topic_ && r.imu_topic.empty() && r.camera_topics.empty() &&
         SameTimeField(r.lidar_time, time_);
}

Status SweepStoreSource::Read(const StreamRequest& request, const StreamHandlers& handlers, StreamReport* report) {
  if (!Serves(request)) return base_->Read(request, handlers, report);
  int64_t delivered = 0;
  for (const Sweep& w : sweeps_) {
    if (w.stamp_ns > request.end_ns) break;  // held in time order: stamps strictly increase
    ++delivered;
    if (handlers.on_scan) handlers.on_scan(Unpack(w));
  }
  if (report) {
    *report = load_report_;
    if (TopicReadStats* t = report->Find(topic_)) t->delivered = delivered;
  }
  return Status::Ok();
}

std::string SweepStoreSource::Describe() const {
  if (!held_) return "LiDAR sweeps read from the recording at every pass (" + not_held_reason_ + ")";
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%lld sweeps, %.2f M points, %.2f GB in memory",
                static_cast<long long>(sweeps_.size()), 1e-6 * static_cast<double>(points_),
                1e-9 * static_cast<double>(bytes_));
  return buf;
}

}  // namespace lvicalib
