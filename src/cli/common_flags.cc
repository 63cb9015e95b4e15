#include "common_flags.h"

#include <sys/stat.h>

#include <cstdlib>

#include "lvicalib/config/rig_config.h"
#include "lvicalib/logging.h"
#include "lvicalib/output_files.h"

DEFINE_string(bag, "", "Recording: a ROS1 .bag file or a folder (docs/folder_format.md).");
DEFINE_string(cam, "", "Kalibr camchain.yaml (cam0 is used).");
DEFINE_string(imu, "", "Kalibr imu.yaml.");
DEFINE_string(target, "", "Kalibr target yaml (checkerboard or aprilgrid).");
DEFINE_string(rig, "", "Rig YAML (configs/rig.example.yaml): LiDAR topic, time field, priors.");
DEFINE_string(lidar_topic, "", "PointCloud2 topic of the LiDAR (overrides the rig YAML).");
DEFINE_string(out, "", "Output folder (created if missing; an existing non-empty folder needs --force).");
DEFINE_bool(force, false,
            "Accept a non-empty --out: the command's own files in it are replaced, no other file is touched.");
DEFINE_int32(threads, 0, "Worker threads (0: all cores).");
DEFINE_string(cache_dir, "", "Detection cache folder (default ~/.cache/lvicalib; 'none' disables).");

namespace lvicalib::cli {

int Fail(const Status& status) {
  LOG(ERROR) << status.message();
  return 1;
}

Status UseRigFilePaths() {
  if (FLAGS_rig.empty()) return Status::Ok();
  auto rig = LoadRigConfig(FLAGS_rig);
  if (!rig.ok()) return rig.status();
  struct Named {
    const char* key;
    const char* flag_name;
    std::string* flag;
    const std::string* path;
  };
  for (const Named& n : {Named{"camchain", "--cam", &FLAGS_cam, &rig->camchain_path},
                         Named{"imu", "--imu", &FLAGS_imu, &rig->imu_path},
                         Named{"target", "--target", &FLAGS_target, &rig->target_path}}) {
    if (n.path->empty()) continue;
    if (!n.flag->empty()) {
      if (*n.flag != *n.path) {
        LOG(WARNING) << FLAGS_rig << ": its " << n.key << " " << *n.path << " is not used: " << n.flag_name
                     << " " << *n.flag << " is";
      }
      continue;
    }
    struct stat st;
    if (stat(n.path->c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
      return Status::Error(FLAGS_rig + ": key '" + n.key + "' names " + *n.path + ", which " +
                           (stat(n.path->c_str(), &st) != 0 ? "does not exist" : "is not a regular file"));
    }
    *n.flag = *n.path;
  }
  return Status::Ok();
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

std::string DetectionCacheDir() {
  if (FLAGS_cache_dir == "none") return "";
  if (!FLAGS_cache_dir.empty()) return FLAGS_cache_dir;
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const char* home = std::getenv("HOME");
  const std::string base = xdg ? xdg : (home ? std::string(home) + "/.cache" : "/tmp");
  const std::string dir = base + "/lvicalib";
  // The cache folder holds earlier detections: a non-empty folder is expected.
  if (Status st = PrepareOutputFolder(dir, OutputFolderOptions{/*force=*/true, {}}); !st.ok()) {
    LOG(WARNING) << st.message() << "; detections are not cached";
    return "";
  }
  return dir;
}

}  // namespace lvicalib::cli
