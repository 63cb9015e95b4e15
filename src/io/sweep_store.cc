#include "lvicalib/io/sweep_store.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstdio>
#include <vector>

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

/// Large blocks, handed out front to back, for the held sweeps' arrays. A
/// 60 s Ouster-128 topic is 1.3 GB: allocated sweep by sweep it was touched
/// in 4 KB pages, and the page faults and zeroing took 60 % of loading it
/// (perf, 7.2 s of the 60 s suite's 37 s). Blocks are mapped at once and
/// offered to the kernel for transparent huge pages (2 MB pages, 512 times
/// fewer faults); where that is refused, they are ordinary pages.
class SweepStoreSource::Arena {
 public:
  static constexpr size_t kBlockBytes = size_t{64} << 20;  // 64 MB: 5 % of a 60 s Ouster-128 topic
  static constexpr size_t kHugePage = size_t{2} << 20;

  Arena() = default;
  Arena(const Arena&) = delete;
  Arena& operator=(const Arena&) = delete;
  ~Arena() {
    for (const Block& b : blocks_) munmap(b.base, b.size);
  }

  /// `bytes` aligned to 16, or nullptr when no memory is left.
  void* Allocate(size_t bytes) {
    bytes = (bytes + 15) & ~size_t{15};
    if (blocks_.empty() || blocks_.back().used + bytes > blocks_.back().size) {
      const size_t size = std::max(kBlockBytes, (bytes + kHugePage - 1) / kHugePage * kHugePage);
      void* base = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (base == MAP_FAILED) return nullptr;
#ifdef MADV_HUGEPAGE
      (void)madvise(base, size, MADV_HUGEPAGE);  // advice only: refused, the pages are 4 KB
#endif
      blocks_.push_back({static_cast<char*>(base), size, 0});
    }
    Block& b = blocks_.back();
    void* p = b.base + b.used;
    b.used += bytes;
    return p;
  }

 private:
  struct Block {
    char* base;
    size_t size, used;
  };
  std::vector<Block> blocks_;
};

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
  bool fits = true;  // every sweep so far held
  int64_t seen = 0;
  h.on_scan = [&](LidarScan&& scan) {
    progress.Update(++seen);
    s->stamps_.push_back(scan.stamp_ns);
    if (!fits) return;
    const int64_t b = HeldBytes(scan);
    if (s->bytes_ + b > options.max_bytes) {
      fits = false;
      char why[200];
      std::snprintf(why, sizeof(why), "%lld sweeps of about %.1f MB do not all fit in the store's %.2f GB",
                    static_cast<long long>(count), 1e-6 * b, 1e-9 * options.max_bytes);
      s->not_held_reason_ = why;
      return;
    }
    if (!s->Hold(std::move(scan))) {
      fits = false;
      s->not_held_reason_ = "the system refused more memory for the sweeps (mmap)";
    }
  };
  const Status st = base->Read(req, h, &s->load_report_);
  progress.Finish();
  LVICALIB_RETURN_IF_ERROR(st);
  s->held_ = !s->sweeps_.empty();
  if (!s->held_) {
    std::vector<Sweep>().swap(s->sweeps_);
    s->arena_.reset();
    s->bytes_ = s->points_ = 0;
  }
  return s;
}

bool SweepStoreSource::Hold(LidarScan&& scan) {
  Sweep w;
  w.stamp_ns = scan.stamp_ns;
  w.frame_id = std::move(scan.frame_id);
  w.width = scan.width;
  w.height = scan.height;
  w.dropped = scan.dropped;
  const size_t n = scan.points.size();
  uint16_t max_ring = 0;
  for (const LidarPoint& p : scan.points) max_ring = std::max(max_ring, p.ring);
  const bool wide = max_ring >= 256;
  if (!arena_) arena_ = std::make_shared<Arena>();
  auto* xyz = static_cast<float*>(arena_->Allocate(3 * n * sizeof(float)));
  auto* dt = static_cast<int32_t*>(arena_->Allocate(n * sizeof(int32_t)));
  void* ring = arena_->Allocate(n * (wide ? sizeof(uint16_t) : sizeof(uint8_t)));
  if (xyz == nullptr || dt == nullptr || ring == nullptr) return false;
  for (size_t i = 0; i < n; ++i) {
    const LidarPoint& p = scan.points[i];
    xyz[3 * i] = p.p_L.x();
    xyz[3 * i + 1] = p.p_L.y();
    xyz[3 * i + 2] = p.p_L.z();
    dt[i] = p.dt_ns;
  }
  if (wide) {
    auto* r = static_cast<uint16_t*>(ring);
    for (size_t i = 0; i < n; ++i) r[i] = scan.points[i].ring;
    w.ring16 = r;
  } else {
    auto* r = static_cast<uint8_t*>(ring);
    for (size_t i = 0; i < n; ++i) r[i] = static_cast<uint8_t>(scan.points[i].ring);
    w.ring8 = r;
  }
  w.points = n;
  w.xyz = xyz;
  w.dt_ns = dt;
  bytes_ += HeldBytes(scan) + static_cast<int64_t>(n * (wide ? 1 : 0));
  points_ += static_cast<int64_t>(n);
  sweeps_.push_back(std::move(w));
  return true;
}

LidarScan SweepStoreSource::Unpack(const Sweep& w) const {
  LidarScan scan;
  scan.stamp_ns = w.stamp_ns;
  scan.frame_id = w.frame_id;
  scan.width = w.width;
  scan.height = w.height;
  scan.dropped = w.dropped;
  const size_t n = w.points;
  scan.points.reserve(n);  // appended, not resized and overwritten (one pass over the memory)
  for (size_t i = 0; i < n; ++i) {
    LidarPoint& p = scan.points.emplace_back();
    p.p_L = Eigen::Vector3f(w.xyz[3 * i], w.xyz[3 * i + 1], w.xyz[3 * i + 2]);
    p.dt_ns = w.dt_ns[i];
    p.ring = w.ring16 != nullptr ? w.ring16[i] : w.ring8[i];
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
    if (w.stamp_ns < request.start_ns) continue;
    ++delivered;
    if (handlers.on_scan) handlers.on_scan(Unpack(w));
  }
  // The sweeps after the held ones, from the recording. Its reader
  // delivers stamps in strictly increasing order, so every sweep it would
  // have delivered after the last held one has a later stamp: starting
  // there gives the same sweeps as a whole read. Only when the load saw a
  // sweep to deliver there: a read of a stretch with no usable sweep fails
  // ("none of its messages could be used") where the whole read would not.
  const int64_t last_held = sweeps_.back().stamp_ns;
  const int64_t from = std::max(request.start_ns, last_held + 1);  // a stamp is below INT64_MAX
  const auto next = std::lower_bound(stamps_.begin(), stamps_.end(), from);
  if (next != stamps_.end() && *next <= request.end_ns) {  // none there when every sweep is held
    StreamRequest rest = request;
    rest.start_ns = from;
    // The time field the load decided on (auto-detection would decide on
    // the stretch's first cloud, not the topic's).
    if (!load_report_.lidar_time_used.IsAuto()) rest.lidar_time = load_report_.lidar_time_used;
    StreamReport rest_report;
    LVICALIB_RETURN_IF_ERROR(base_->Read(rest, handlers, &rest_report));
    if (const TopicReadStats* t = rest_report.Find(topic_)) delivered += t->delivered;
  }
  if (report) {
    *report = load_report_;
    if (TopicReadStats* t = report->Find(topic_)) t->delivered = delivered;
  }
  return Status::Ok();
}

std::string SweepStoreSource::frame_id() const {
  for (const TopicReadStats& t : load_report_.topics) {
    if (t.topic == topic_) return t.frame_id;
  }
  return std::string();
}

std::string SweepStoreSource::Describe() const {
  if (!held_) return "LiDAR sweeps read from the recording at every pass (" + not_held_reason_ + ")";
  char buf[320];
  if (complete()) {
    std::snprintf(buf, sizeof(buf), "%lld sweeps, %.2f M points, %.2f GB in memory",
                  static_cast<long long>(sweeps_.size()), 1e-6 * static_cast<double>(points_),
                  1e-9 * static_cast<double>(bytes_));
  } else {
    std::snprintf(buf, sizeof(buf),
                  "the first %lld of %lld sweeps in memory (%.2f M points, %.2f GB), the other %lld read from "
                  "the recording at every pass (%s)",
                  static_cast<long long>(sweeps_.size()), static_cast<long long>(stamps_.size()),
                  1e-6 * static_cast<double>(points_), 1e-9 * static_cast<double>(bytes_),
                  static_cast<long long>(stamps_.size() - sweeps_.size()),
                  not_held_reason_.c_str());
  }
  return buf;
}

}  // namespace lvicalib
