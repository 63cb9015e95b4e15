#include "common_flags.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "lvicalib/logging.h"

DEFINE_string(bag, "", "Recording: a ROS1 .bag file or a folder (docs/folder_format.md).");
DEFINE_string(cam, "", "Kalibr camchain.yaml (cam0 is used).");
DEFINE_string(imu, "", "Kalibr imu.yaml.");
DEFINE_string(target, "", "Kalibr target yaml (checkerboard).");
DEFINE_string(rig, "", "Rig YAML (configs/rig.example.yaml): LiDAR topic, time field, priors.");
DEFINE_string(lidar_topic, "", "PointCloud2 topic of the LiDAR (overrides the rig YAML).");
DEFINE_string(out, "", "Output folder (created if missing).");
DEFINE_int32(threads, 0, "Worker threads (0: all cores).");
DEFINE_string(cache_dir, "", "Detection cache folder (default ~/.cache/lvicalib; 'none' disables).");

namespace lvicalib::cli {

int Fail(const Status& status) {
  LOG(ERROR) << status.message();
  return 1;
}

StatusOr<CameraInputs> OpenCameraInputs() {
  CameraInputs in;
  auto chain = LoadCameraChain(FLAGS_cam);
  if (!chain.ok()) return chain.status();
  in.chain = std::move(chain).value();
  auto target = LoadTargetConfig(FLAGS_target);
  if (!target.ok()) return target.status();
  in.target = std::move(target).value();
  auto source = OpenRecording(FLAGS_bag);
  if (!source.ok()) return source.status();
  in.source = std::move(source).value();
  auto topic = ResolveCameraTopic(in.source->Topics(), in.camera().rostopic);
  if (!topic.ok()) return topic.status().WithContext(FLAGS_bag);
  in.topic = *topic;
  return in;
}

Status EnsureOutputDir(const std::string& path) {
  namespace fs = std::filesystem;
  if (path.empty()) return Status::Error("the output folder is empty");
  std::error_code ec;
  const fs::path dir(path);
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    return Status::Error(path + ": exists and is not a folder");
  }
  fs::create_directories(dir, ec);
  if (ec) return Status::Error(path + ": cannot create the folder (" + ec.message() + ")");
  // Writable? A probe file, removed at once.
  const fs::path probe = dir / ".lvicalib-write-probe";
  {
    std::ofstream f(probe);
    if (!f || !(f << "probe") || !(f.flush())) {
      return Status::Error(path + ": the folder is not writable");
    }
  }
  fs::remove(probe, ec);
  return Status::Ok();
}

std::string DetectionCacheDir() {
  if (FLAGS_cache_dir == "none") return "";
  if (!FLAGS_cache_dir.empty()) return FLAGS_cache_dir;
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const char* home = std::getenv("HOME");
  const std::string base = xdg ? xdg : (home ? std::string(home) + "/.cache" : "/tmp");
  const std::string dir = base + "/lvicalib";
  if (Status st = EnsureOutputDir(dir); !st.ok()) {
    LOG(WARNING) << st.message() << "; detections are not cached";
    return "";
  }
  return dir;
}

}  // namespace lvicalib::cli
