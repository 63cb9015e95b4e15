// lvicalib info: the calibration-aware summary a user runs first.
#include <iostream>

#include <gflags/gflags.h>

#include "lvicalib/config/camchain.h"
#include "lvicalib/config/imu_config.h"
#include "lvicalib/config/rig_config.h"
#include "lvicalib/io/recording_summary.h"
#include "lvicalib/io/sensor_source.h"
#include "common_flags.h"
#include "lvicalib/logging.h"

DEFINE_string(lidar_time_field, "",
              "Per-point time as name:unit:base, e.g. t:ns:relative or timestamp:s:absolute "
              "(default: auto-detect; overrides the rig YAML).");

namespace lvicalib::cli {
namespace {

StatusOr<TimeFieldSpec> ParseTimeFieldFlag(const std::string& text) {
  const size_t a = text.find(':');
  const size_t b = a == std::string::npos ? a : text.find(':', a + 1);
  if (b == std::string::npos) {
    return Status::Error("--lidar_time_field should be name:unit:base, e.g. t:ns:relative, but is '" +
                         text + "'");
  }
  TimeFieldSpec spec;
  spec.name = text.substr(0, a);
  if (spec.name.empty()) {
    return Status::Error("--lidar-time-field: the field name (before the first ':') is empty in '" + text + "'");
  }
  auto unit = ParseTimeUnit(text.substr(a + 1, b - a - 1));
  if (!unit.ok()) return unit.status().WithContext("--lidar_time_field");
  auto base = ParseTimeReference(text.substr(b + 1));
  if (!base.ok()) return base.status().WithContext("--lidar_time_field");
  spec.unit = *unit;
  spec.reference = *base;
  return spec;
}

}  // namespace

int RunInfo() {
  if (FLAGS_bag.empty()) {
    return Fail(Status::Error("lvicalib info: --bag is required (a .bag file or a folder)"));
  }
  SummaryOptions options;
  if (!FLAGS_rig.empty()) {
    auto rig = LoadRigConfig(FLAGS_rig);
    if (!rig.ok()) return Fail(rig.status());
    options.lidar_topic = rig->lidar_topic;
    options.lidar_time = rig->lidar_time;
  }
  if (!FLAGS_lidar_topic.empty()) options.lidar_topic = FLAGS_lidar_topic;
  if (!FLAGS_lidar_time_field.empty()) {
    auto spec = ParseTimeFieldFlag(FLAGS_lidar_time_field);
    if (!spec.ok()) return Fail(spec.status());
    options.lidar_time = *spec;
  }
  auto source = OpenRecording(FLAGS_bag);
  if (!source.ok()) return Fail(source.status());

  if (!FLAGS_imu.empty()) {
    auto imu = LoadImuConfig(FLAGS_imu);
    if (!imu.ok()) return Fail(imu.status());
    options.imu_topic = imu->rostopic;
    options.expected_imu_rate_hz = imu->update_rate_hz;
    options.still.gyroscope_noise_density = imu->gyroscope_noise_density;
    options.still.accelerometer_noise_density = imu->accelerometer_noise_density;
  }
  if (!FLAGS_cam.empty()) {
    auto chain = LoadCameraChain(FLAGS_cam);
    if (!chain.ok()) return Fail(chain.status());
    for (const auto& cam : chain->cameras) {
      auto topic = ResolveCameraTopic((*source)->Topics(), cam.rostopic);
      if (!topic.ok()) return Fail(topic.status().WithContext(FLAGS_bag + " (" + FLAGS_cam + " " + cam.name + ")"));
      options.camera_topics.push_back(*topic);
    }
    options.expected_image_width = chain->cameras.front().intrinsics.width;
    options.expected_image_height = chain->cameras.front().intrinsics.height;
  }
  auto summary = SummarizeRecording(**source, options);
  if (!summary.ok()) return Fail(summary.status());
  std::cout << FormatSummary(*summary);
  return 0;
}

}  // namespace lvicalib::cli
