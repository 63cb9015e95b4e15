#include "lvicalib/io/recording_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "lvicalib/io/image_decode.h"
#include "lvicalib/progress.h"
#include "lvicalib/still_detection.h"
#include "lvicalib/time.h"

namespace lvicalib {
namespace {

constexpr double kMinImuRateHz = 100.0;

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

StreamTiming Timing(const std::vector<int64_t>& stamps) {
  StreamTiming t;
  t.count = static_cast<int64_t>(stamps.size());
  if (stamps.empty()) return t;
  t.first_ns = stamps.front();
  t.last_ns = stamps.back();
  t.duration_s = NsToSeconds(t.last_ns - t.first_ns);
  if (stamps.size() < 2) return t;
  t.mean_rate_hz = (stamps.size() - 1) / t.duration_s;
  std::vector<double> periods;
  periods.reserve(stamps.size() - 1);
  for (size_t i = 1; i < stamps.size(); ++i) {
    const double dt = NsToSeconds(stamps[i] - stamps[i - 1]);
    periods.push_back(dt);
    if (dt > t.largest_gap_s) {
      t.largest_gap_s = dt;
      t.largest_gap_at_ns = stamps[i];
    }
  }
  t.median_period_s = Median(periods);
  return t;
}

// Still windows (still_detection.h) in fixed time bins of the still start's
// window length: the still start and the share of still time.
struct ImuAccumulator {
  explicit ImuAccumulator(const StillStartOptions& still) : still_(still) {}
  StillStartOptions still_;
  std::vector<int64_t> stamps;
  std::vector<ImuWindowSpread> windows;
  int64_t window_start_ns = 0;
  double max_gyro = 0.0;
  void Add(const ImuSample& s) {
    if (stamps.empty()) window_start_ns = s.t_ns;
    stamps.push_back(s.t_ns);
    const auto idx = static_cast<size_t>(NsToSeconds(s.t_ns - window_start_ns) / still_.window_s);
    if (idx >= windows.size()) windows.resize(idx + 1);
    windows[idx].Add(s);
    max_gyro = std::max(max_gyro, s.omega_I.norm());
  }
  ImuTopicSummary Summarize(double rate_hz) const {
    const StillThresholds thresholds = StillThresholdsFor(still_, rate_hz);
    ImuTopicSummary out;
    out.max_gyro_norm = max_gyro;
    int64_t static_windows = 0, filled = 0;
    bool in_start = true;
    Eigen::Vector3d accel_sum = Eigen::Vector3d::Zero();
    int64_t accel_n = 0;
    for (const ImuWindowSpread& w : windows) {
      if (w.n == 0) continue;
      ++filled;
      const bool still = w.IsStill(thresholds);
      static_windows += still;
      if (in_start && still) {
        out.static_start_s += still_.window_s;
        accel_sum += w.sum_a;
        accel_n += w.n;
      } else {
        in_start = false;
      }
    }
    if (accel_n == 0) {
      for (const ImuWindowSpread& w : windows) {
        accel_sum += w.sum_a;
        accel_n += w.n;
      }
    }
    out.mean_accel_norm = accel_n > 0 ? (accel_sum / accel_n).norm() : 0.0;
    out.fraction_static = filled > 0 ? static_cast<double>(static_windows) / filled : 0.0;
    return out;
  }
};

struct CloudAccumulator {
  std::vector<int64_t> stamps;
  int64_t points = 0, dropped_nan = 0, dropped_zero = 0, dropped_time = 0;
  std::vector<double> spans;
  int64_t min_dt = std::numeric_limits<int64_t>::max(), max_dt = std::numeric_limits<int64_t>::min();
  uint32_t width = 0, height = 0;
  int rings = 0;
  void Add(const LidarScan& scan) {
    if (stamps.empty()) {
      width = scan.width;
      height = scan.height;
      std::set<uint16_t> ring_set;
      for (const auto& p : scan.points) ring_set.insert(p.ring);
      rings = static_cast<int>(ring_set.size());
    }
    stamps.push_back(scan.stamp_ns);
    points += static_cast<int64_t>(scan.points.size());
    dropped_nan += scan.dropped.non_finite;
    dropped_zero += scan.dropped.zero_range;
    dropped_time += scan.dropped.time_out_of_scan;
    if (!scan.points.empty()) {
      int32_t lo = scan.points.front().dt_ns, hi = lo;
      for (const auto& p : scan.points) {
        lo = std::min(lo, p.dt_ns);
        hi = std::max(hi, p.dt_ns);
      }
      spans.push_back(NsToSeconds(static_cast<int64_t>(hi) - lo));
      min_dt = std::min<int64_t>(min_dt, lo);
      max_dt = std::max<int64_t>(max_dt, hi);
    }
  }
};

struct ImageAccumulator {
  std::vector<int64_t> stamps;
  ImageTopicSummary summary;
  std::vector<std::string> errors;
  int64_t failures = 0;
  void Add(ImageMessage&& msg) {
    if (stamps.empty()) {
      summary.encoding = msg.encoding;
      summary.compressed = msg.compressed;
      summary.width = static_cast<int>(msg.width);
      summary.height = static_cast<int>(msg.height);
    }
    // Decode the first image (sizes of compressed ones) and check every raw
    // one cheaply; compressed payloads are only checked for emptiness.
    if (stamps.empty() || (!msg.compressed && msg.data.size() < size_t(msg.step) * msg.height) ||
        msg.data.empty() || (!msg.compressed && (msg.width == 0 || msg.height == 0))) {
      Image img;
      const Status st = DecodeImage(msg, ImageColor::kNative, &img);
      if (!st.ok()) {
        ++failures;
        if (errors.size() < 5) errors.push_back(st.message());
        return;
      }
      if (stamps.empty()) {
        summary.width = img.width;
        summary.height = img.height;
        summary.channels = img.channels;
      }
    }
    stamps.push_back(msg.stamp_ns);
  }
};

std::string Fmt(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string Fmt(const char* fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, args);
  va_end(args);
  return buf;
}

void TimingWarnings(const TopicSummary& t, std::vector<std::string>* warnings) {
  if (t.timing.count == 0) {
    warnings->push_back("'" + t.topic + "': no usable messages");
    return;
  }
  if (t.non_monotonic > 0) {
    warnings->push_back(Fmt("'%s': %lld messages with stamps going backwards or repeated (dropped)",
                            t.topic.c_str(), static_cast<long long>(t.non_monotonic)));
  }
  if (t.decode_failures > 0) {
    warnings->push_back(Fmt("'%s': %lld messages could not be decoded (dropped): %s",
                            t.topic.c_str(), static_cast<long long>(t.decode_failures),
                            t.errors.empty() ? "" : t.errors.front().c_str()));
  }
  if (t.timing.median_period_s > 0 && t.timing.largest_gap_s > 3.0 * t.timing.median_period_s &&
      t.timing.largest_gap_s > 0.005) {
    warnings->push_back(Fmt("'%s': gap of %.3f s (%.0fx the median period) before stamp %lld ns",
                            t.topic.c_str(), t.timing.largest_gap_s,
                            t.timing.largest_gap_s / t.timing.median_period_s,
                            static_cast<long long>(t.timing.largest_gap_at_ns)));
  }
}

}  // namespace

StatusOr<RecordingSummary> SummarizeRecording(SensorSource& source, const SummaryOptions& options) {
  RecordingSummary summary;
  summary.path = source.path();
  const std::vector<TopicInfo> topics = source.Topics();

  StreamRequest request;
  request.lidar_time = options.lidar_time;
  request.image_payloads = true;
  // Each kind of stream: the configured topic, else every topic of that type
  // (the first IMU only).
  request.imu_topic = options.imu_topic;
  request.camera_topics = options.camera_topics;
  std::vector<std::string> clouds;
  if (!options.lidar_topic.empty()) clouds.push_back(options.lidar_topic);
  for (const auto& t : topics) {
    if (IsRosType(t.type, kImuType) && options.imu_topic.empty() && request.imu_topic.empty()) {
      request.imu_topic = t.name;
    } else if (IsRosType(t.type, kPointCloud2Type) && options.lidar_topic.empty()) {
      clouds.push_back(t.name);
    } else if ((IsRosType(t.type, kImageType) || IsRosType(t.type, kCompressedImageType)) &&
               options.camera_topics.empty()) {
      request.camera_topics.push_back(t.name);
    }
  }
  // Several IMU topics: only the first is summarised; list the rest.
  std::set<std::string> read;
  if (!request.imu_topic.empty()) read.insert(request.imu_topic);
  for (const auto& c : clouds) read.insert(c);
  for (const auto& c : request.camera_topics) read.insert(c);
  for (const auto& t : topics) {
    if (!read.count(t.name)) summary.other_topics.push_back(t);
  }
  if (read.empty()) {
    summary.warnings.push_back("no sensor_msgs Imu, PointCloud2, Image or CompressedImage topic: nothing here to "
                               "calibrate from (" + std::to_string(topics.size()) + " other topic(s))");
  }

  int64_t total = 0;
  for (const auto& t : topics) {
    if (read.count(t.name)) total += t.message_count;
  }
  Progress progress("reading " + source.path().substr(source.path().rfind('/') + 1), total,
                    options.show_progress && Progress::DefaultEnabled());
  int64_t done = 0;

  ImuAccumulator imu(options.still);
  std::map<std::string, CloudAccumulator> cloud_acc;
  std::map<std::string, ImageAccumulator> image_acc;
  std::map<std::string, StreamReport> reports;
  std::string current_cloud;
  StreamHandlers handlers;
  handlers.on_imu = [&](const ImuSample& s) {
    imu.Add(s);
    progress.Update(++done);
  };
  handlers.on_scan = [&](LidarScan&& scan) {
    cloud_acc[current_cloud].Add(scan);
    progress.Update(++done);
  };
  handlers.on_image = [&](ImageMessage&& msg) {
    image_acc[msg.topic].Add(std::move(msg));
    progress.Update(++done);
  };
  // One pass for IMU + cameras + the first cloud topic; further cloud topics
  // (rare) in their own pass, since a request carries one LiDAR topic.
  if (clouds.empty()) clouds.push_back("");
  for (size_t i = 0; i < clouds.size(); ++i) {
    StreamRequest r = request;
    r.lidar_topic = clouds[i];
    if (i > 0) {
      r.imu_topic.clear();
      r.camera_topics.clear();
    }
    current_cloud = clouds[i];
    StreamReport report;
    LVICALIB_RETURN_IF_ERROR(source.Read(r, handlers, &report));
    reports[clouds[i]] = report;
  }
  progress.Finish();

  auto fill_stats = [&](TopicSummary* t) {
    for (auto& [cloud, report] : reports) {
      if (TopicReadStats* s = report.Find(t->topic)) {
        t->type = s->type;
        t->messages = s->messages;
        t->non_monotonic = s->non_monotonic;
        t->decode_failures += s->decode_failures;
        t->errors.insert(t->errors.end(), s->first_errors.begin(), s->first_errors.end());
        return;
      }
    }
  };

  if (!request.imu_topic.empty()) {
    TopicSummary t;
    t.topic = request.imu_topic;
    fill_stats(&t);
    t.timing = Timing(imu.stamps);
    t.imu = imu.Summarize(t.timing.mean_rate_hz);
    TimingWarnings(t, &summary.warnings);
    if (t.timing.count > 1) {
      if (t.timing.mean_rate_hz < kMinImuRateHz) {
        summary.warnings.push_back(Fmt("'%s': IMU rate %.1f Hz is low for calibration (want >= %.0f Hz)",
                                       t.topic.c_str(), t.timing.mean_rate_hz, kMinImuRateHz));
      }
      if (options.expected_imu_rate_hz > 0 &&
          std::abs(t.timing.mean_rate_hz - options.expected_imu_rate_hz) >
              0.1 * options.expected_imu_rate_hz) {
        summary.warnings.push_back(Fmt("'%s': measured rate %.1f Hz differs from imu.yaml update_rate %.1f Hz",
                                       t.topic.c_str(), t.timing.mean_rate_hz,
                                       options.expected_imu_rate_hz));
      }
      if (t.imu->fraction_static > 0.95) {
        summary.warnings.push_back(Fmt("'%s': the rig is still in %.0f%% of the recording: without "
                                       "motion the extrinsics are not observable",
                                       t.topic.c_str(), 100.0 * t.imu->fraction_static));
      }
      if (t.imu->static_start_s < 1.0) {
        summary.warnings.push_back(Fmt("'%s': no still start of at least 1 s (%.1f s found): gravity "
                                       "will be initialised from the first board poses",
                                       t.topic.c_str(), t.imu->static_start_s));
      }
      if (t.imu->static_start_s > 0 &&
          (t.imu->mean_accel_norm < 9.0 || t.imu->mean_accel_norm > 10.6)) {
        summary.warnings.push_back(Fmt("'%s': still specific force is %.3f m/s^2, far from gravity "
                                       "(%s)",
                                       t.topic.c_str(), t.imu->mean_accel_norm,
                                       t.imu->mean_accel_norm < 1.5 ? "accelerations in g?"
                                                                    : "wrong units or scale?"));
      }
    }
    summary.topics.push_back(t);
  }
  for (const auto& name : clouds) {
    if (name.empty()) continue;
    TopicSummary t;
    t.topic = name;
    fill_stats(&t);
    const CloudAccumulator& acc = cloud_acc[name];
    t.timing = Timing(acc.stamps);
    CloudTopicSummary c;
    c.time_field = reports[name].lidar_time_used.Describe();
    c.time_auto_detected = options.lidar_time.IsAuto();
    c.layout = reports[name].lidar_layout;
    const int64_t returns = acc.points + acc.dropped_nan + acc.dropped_zero + acc.dropped_time;
    c.mean_points = acc.stamps.empty() ? 0.0 : static_cast<double>(acc.points) / acc.stamps.size();
    c.dropped_fraction =
        returns > 0 ? static_cast<double>(returns - acc.points) / returns : 0.0;
    c.dropped_non_finite = acc.dropped_nan;
    c.dropped_zero = acc.dropped_zero;
    c.dropped_time = acc.dropped_time;
    c.median_time_span_s = Median(acc.spans);
    if (!acc.spans.empty()) {
      c.min_dt_s = NsToSeconds(acc.min_dt);
      c.max_dt_s = NsToSeconds(acc.max_dt);
    }
    c.width = acc.width;
    c.height = acc.height;
    c.rings = acc.rings;
    t.cloud = c;
    TimingWarnings(t, &summary.warnings);
    if (t.timing.count > 0 && c.median_time_span_s < 1e-6) {
      summary.warnings.push_back("'" + name +
                                 "': all points of a scan share one time: motion distortion "
                                 "cannot be compensated (is the time field right?)");
    }
    if (acc.dropped_time > 0) {
      summary.warnings.push_back(
          Fmt("'%s': %lld points with times more than 1 s from their scan stamp (dropped): check "
              "the time field's unit and base",
              name.c_str(), static_cast<long long>(acc.dropped_time)));
    }
    summary.topics.push_back(t);
  }
  for (const auto& name : request.camera_topics) {
    TopicSummary t;
    t.topic = name;
    fill_stats(&t);
    ImageAccumulator& acc = image_acc[name];
    t.decode_failures += acc.failures;
    t.errors.insert(t.errors.end(), acc.errors.begin(), acc.errors.end());
    t.timing = Timing(acc.stamps);
    t.image = acc.summary;
    TimingWarnings(t, &summary.warnings);
    if (options.expected_image_width > 0 && t.timing.count > 0 &&
        (t.image->width != options.expected_image_width ||
         t.image->height != options.expected_image_height)) {
      summary.warnings.push_back(Fmt("'%s': images are %dx%d but camchain resolution is %dx%d",
                                     name.c_str(), t.image->width, t.image->height,
                                     options.expected_image_width, options.expected_image_height));
    }
    summary.topics.push_back(t);
  }
  return summary;
}

std::string FormatSummary(const RecordingSummary& s) {
  std::ostringstream os;
  os << "Recording: " << s.path << "\n";
  for (const auto& t : s.topics) {
    os << "\n" << t.topic << "  [" << t.type << "]\n";
    os << Fmt("  messages %lld (used %lld), duration %.3f s, mean rate %.2f Hz, median period %.4f s\n",
              static_cast<long long>(t.messages), static_cast<long long>(t.timing.count),
              t.timing.duration_s, t.timing.mean_rate_hz, t.timing.median_period_s);
    os << Fmt("  largest gap %.4f s, non-monotonic stamps %lld, undecodable %lld\n",
              t.timing.largest_gap_s, static_cast<long long>(t.non_monotonic),
              static_cast<long long>(t.decode_failures));
    if (t.imu) {
      os << Fmt("  still start %.1f s, still %.0f%% of the time, |a| at rest %.4f m/s^2, max |w| %.2f rad/s\n",
                t.imu->static_start_s, 100.0 * t.imu->fraction_static, t.imu->mean_accel_norm,
                t.imu->max_gyro_norm);
    }
    if (t.cloud) {
      const auto& c = *t.cloud;
      os << "  time field " << c.time_field << (c.time_auto_detected ? " (auto-detected)" : " (configured)")
         << "\n";
      os << Fmt("  cloud %ux%u, %d rings, %.0f points per scan kept, %.1f%% of returns dropped "
                "(NaN %lld, zero %lld, time %lld)\n",
                c.width, c.height, c.rings, c.mean_points, 100.0 * c.dropped_fraction,
                static_cast<long long>(c.dropped_non_finite), static_cast<long long>(c.dropped_zero),
                static_cast<long long>(c.dropped_time));
      os << Fmt("  per-point times: median span %.4f s per scan, range [%.4f, %.4f] s from the stamp\n",
                c.median_time_span_s, c.min_dt_s, c.max_dt_s);
      os << "  layout " << c.layout << "\n";
    }
    if (t.image) {
      os << Fmt("  %s %s, %dx%d, %d channel(s)\n", t.image->compressed ? "compressed" : "raw",
                t.image->encoding.c_str(), t.image->width, t.image->height, t.image->channels);
    }
  }
  if (!s.other_topics.empty()) {
    os << "\nOther topics (not used):\n";
    for (const auto& t : s.other_topics) {
      const bool usable = IsRosType(t.type, kImuType) || IsRosType(t.type, kPointCloud2Type) ||
                          IsRosType(t.type, kImageType) || IsRosType(t.type, kCompressedImageType);
      os << "  " << t.name << "  [" << t.type << "]  " << t.message_count << " messages"
         << (usable ? "" : "  (not a type lvicalib calibrates from)") << "\n";
    }
  }
  os << "\n";
  if (s.warnings.empty()) {
    os << "No warnings.\n";
  } else {
    os << "Warnings (" << s.warnings.size() << "):\n";
    for (const auto& w : s.warnings) os << "  - " << w << "\n";
  }
  return os.str();
}

}  // namespace lvicalib
