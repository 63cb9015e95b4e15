// The calibration-aware summary of a recording that `lvicalib info` prints:
// per topic rates, gaps and stamp problems; per cloud topic the time field,
// points per scan, dropped returns and the spread of per-point times; per
// image topic encoding and size; and the warnings a calibration needs.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "lvicalib/io/sensor_source.h"
#include "lvicalib/status.h"
#include "lvicalib/still_detection.h"

namespace lvicalib {

struct StreamTiming {
  int64_t count = 0;  ///< messages delivered (after dropping bad/non-monotonic ones)
  int64_t first_ns = 0, last_ns = 0;
  double duration_s = 0.0;
  double mean_rate_hz = 0.0;
  double median_period_s = 0.0;
  double largest_gap_s = 0.0;
  int64_t largest_gap_at_ns = 0;  ///< stamp of the message after the largest gap
};

struct CloudTopicSummary {
  std::string time_field;  ///< TimeFieldSpec::Describe() of the field used
  bool time_auto_detected = true;
  std::string layout;
  double mean_points = 0.0;         ///< kept points per scan
  double dropped_fraction = 0.0;    ///< of all returns in the clouds
  int64_t dropped_non_finite = 0, dropped_zero = 0, dropped_time = 0;
  double median_time_span_s = 0.0;  ///< per scan: max(dt) - min(dt), the motion-distortion span
  double min_dt_s = 0.0, max_dt_s = 0.0;  ///< over all points, relative to the stamps
  uint32_t width = 0, height = 0;   ///< of the first cloud
  int rings = 0;                    ///< distinct ring values seen in the first cloud
};

struct ImageTopicSummary {
  std::string encoding;  ///< raw encoding or compressed format
  bool compressed = false;
  int width = 0, height = 0;  ///< of the first image (decoded if compressed)
  int channels = 0;
};

struct ImuTopicSummary {
  double mean_accel_norm = 0.0;       ///< m/s^2 over the first static window (or all)
  double static_start_s = 0.0;        ///< duration of the initial still period
  double fraction_static = 0.0;       ///< share of still windows (still_detection.h)
  double max_gyro_norm = 0.0;         ///< rad/s
};

struct TopicSummary {
  std::string topic;
  std::string type;
  int64_t messages = 0;  ///< in the recording
  int64_t non_monotonic = 0;
  int64_t decode_failures = 0;
  std::vector<std::string> errors;
  StreamTiming timing;
  std::optional<CloudTopicSummary> cloud;
  std::optional<ImageTopicSummary> image;
  std::optional<ImuTopicSummary> imu;
};

struct RecordingSummary {
  std::string path;
  std::vector<TopicSummary> topics;  ///< the topics read
  std::vector<TopicInfo> other_topics;  ///< present but not read (unsupported types)
  std::vector<std::string> warnings;
};

struct SummaryOptions {
  /// Topics to summarise. For each kind left empty: every topic of that type
  /// in the recording (the first one for IMU).
  std::string imu_topic;
  std::string lidar_topic;
  std::vector<std::string> camera_topics;
  TimeFieldSpec lidar_time;
  /// Expectations from the configs, checked when set (> 0).
  double expected_imu_rate_hz = 0.0;
  int expected_image_width = 0, expected_image_height = 0;
  /// What counts as still (its noise densities from imu.yaml when given).
  StillStartOptions still;
  bool show_progress = true;
};

/// Reads the recording once and computes the summary. Fails on structural
/// problems (missing topic, wrong type, unreadable bag or cloud layout).
StatusOr<RecordingSummary> SummarizeRecording(SensorSource& source, const SummaryOptions& options);

/// Human-readable text of a summary (what `lvicalib info` prints).
std::string FormatSummary(const RecordingSummary& summary);

}  // namespace lvicalib
