#include "lvicalib/calib/calibration_data.h"

#include "lvicalib/progress.h"

namespace lvicalib {

std::string CalibrationModeName(CalibrationMode m) {
  switch (m) {
    case CalibrationMode::kJoint: return "joint";
    case CalibrationMode::kCameraImu: return "camera-imu";
    case CalibrationMode::kLidarImu: return "lidar-imu";
  }
  return "?";
}

StatusOr<CalibrationMode> ParseCalibrationMode(const std::string& name) {
  for (auto m : {CalibrationMode::kJoint, CalibrationMode::kCameraImu, CalibrationMode::kLidarImu}) {
    if (CalibrationModeName(m) == name) return m;
  }
  return Status::Error("--mode should be joint, camera-imu or lidar-imu, but is '" + name + "'");
}

Status CalibrationData::ForEachSweep(const std::string& stage, bool progress_on,
                                     const std::function<void(LidarScan&&)>& on_scan) const {
  const std::vector<TopicInfo> topics = source->Topics();  // by value: keep it alive
  const TopicInfo* topic = FindTopic(topics, lidar_topic);
  Progress progress(stage, topic ? topic->message_count : 0, progress_on && Progress::DefaultEnabled());
  int64_t seen = 0;
  StreamRequest req;
  req.lidar_topic = lidar_topic;
  req.lidar_time = lidar_time;
  StreamHandlers h;
  h.on_scan = [&](LidarScan&& scan) {
    progress.Update(++seen);
    on_scan(std::move(scan));
  };
  const Status st = source->Read(req, h, nullptr);
  progress.Finish();
  return st;
}

}  // namespace lvicalib
