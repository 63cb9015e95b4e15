// lvicalib simulate: the embedded default data set, with ground truth.
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <tuple>
#include <iostream>

#include <gflags/gflags.h>

#include "common_flags.h"
#include "log_routing.h"
#include "lvicalib/logging.h"
#include "lvicalib/output_files.h"
#include "lvicalib/sim/random_rig.h"
#include "lvicalib/sim/simulator.h"

DEFINE_string(scenario, "configs/sim/paper_suite.yaml", "Scenario YAML (configs/sim/*.yaml).");
DEFINE_int64(seed, -1, "Random seed (default: the scenario's).");
DEFINE_double(duration, -1.0, "Duration in seconds (default: the scenario's).");
DEFINE_string(camera_offset, "",
              "Camera clock offset dt_I_C, s (t_I = t_C + dt_I_C; a camera 25 ms late is -0.025). Default: the "
              "scenario's.");
DEFINE_string(lidar_offset, "", "LiDAR clock offset dt_I_L, s (t_I = t_L + dt_I_L). Default: the scenario's.");
DEFINE_int64(random_rig, -1,
             "Draw the sensors, mounts, board and clocks from this seed (sim/random_rig.h) into the --scenario's "
             "room and motion; writes random_rig.yaml with what was drawn.");

DEFINE_string(format, "ros1",
              "The recording's format: ros1 (DIR/data.bag), sqlite3 (a ROS 2 bag: the rosbag2 folder DIR/data/ "
              "with metadata.yaml and data_0.db3) or mcap (DIR/data.mcap); ROS 2's are CDR messages.");

namespace lvicalib::cli {
namespace {

// A relative --scenario that is not found from the working directory is
// looked up in the installed configs: `cmake --install` and the .deb put
// configs/ in <prefix>/share/lvicalib beside <prefix>/bin/lvicalib, so that
// the default works from any folder once installed, whatever the prefix.
std::string ResolveScenario(const std::string& path) {
  struct stat st;
  if (path.empty() || path[0] == '/' || stat(path.c_str(), &st) == 0) return path;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return path;
  const std::filesystem::path installed = exe.parent_path().parent_path() / "share" / "lvicalib" / path;
  return std::filesystem::is_regular_file(installed, ec) ? installed.string() : path;
}

}  // namespace

int RunSimulate() {
  if (FLAGS_out.empty()) {
    LOG(ERROR) << "lvicalib simulate: --out is required";
    return 1;
  }
  auto scenario = sim::LoadScenario(ResolveScenario(FLAGS_scenario));
  if (!scenario.ok()) {
    LOG(ERROR) << scenario.status().message();
    return 1;
  }
  sim::RandomRigSummary drawn;
  if (FLAGS_random_rig >= 0) {
    *scenario = sim::DrawRandomRig(*scenario, static_cast<uint64_t>(FLAGS_random_rig), &drawn);
  }
  for (auto [name, text, out] :
       {std::tuple<const char*, const std::string&, double*>{"--camera-offset", FLAGS_camera_offset,
                                                             &scenario->camera.dt_I_C_s},
        {"--lidar-offset", FLAGS_lidar_offset, &scenario->lidar.dt_I_L_s}}) {
    if (text.empty()) continue;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !(std::abs(v) <= 1.0)) {
      LOG(ERROR) << "lvicalib simulate: " << name << " should be a clock offset in seconds within [-1, 1], but is '"
                 << text << "'";
      return 1;
    }
    *out = v;
  }
  auto format = ParseRecordingFormat(FLAGS_format);
  if (!format.ok()) return Fail(Status::Error("lvicalib simulate: --format: " + format.status().message()));
  const std::string recording = sim::RecordingPath(FLAGS_out, *format);
  if (Status st = PrepareOutputFolder(
          FLAGS_out, OutputFolderOptions{FLAGS_force, {recording.substr(FLAGS_out.size() + 1), "gt_trajectory.csv", "camchain.yaml", "imu.yaml",
                                                        "target.yaml", "rig.yaml", "gt.yaml", "random_rig.yaml", kLogFileName}});
      !st.ok()) {
    return Fail(st);
  }
  if (Status st = LogToFile(FLAGS_out + "/" + kLogFileName); !st.ok()) return Fail(st);
  sim::SimulateOptions options;
  options.out_dir = FLAGS_out;
  if (FLAGS_seed >= 0) options.seed = static_cast<uint64_t>(FLAGS_seed);
  if (FLAGS_duration != -1.0) options.duration_s = FLAGS_duration;
  options.threads = FLAGS_threads;
  options.format = *format;
  auto report = sim::Simulate(*scenario, options);
  if (!report.ok()) {
    LOG(ERROR) << report.status().message();
    return 1;
  }
  std::printf("Wrote %s (%s): %lld IMU samples, %lld scans, %lld images, %.1f MB in %.1f s\n",
              recording.c_str(), RecordingFormatName(*format).c_str(), static_cast<long long>(report->imu_samples),
              static_cast<long long>(report->scans), static_cast<long long>(report->images),
              report->bag_bytes / 1e6, report->wall_s);
  std::printf("Ground truth: %s/gt.yaml, %s/gt_trajectory.csv\n", FLAGS_out.c_str(), FLAGS_out.c_str());
  if (FLAGS_random_rig >= 0) {
    drawn.dt_I_C_s = scenario->camera.dt_I_C_s;  // after --camera-offset / --lidar-offset
    drawn.dt_I_L_s = scenario->lidar.dt_I_L_s;
    drawn.duration_s = options.duration_s ? *options.duration_s : scenario->duration_s;
    if (Status st = WriteFileAtomically(FLAGS_out + "/random_rig.yaml", drawn.Yaml()); !st.ok()) return Fail(st);
    std::printf("Random rig %lld: %s", static_cast<long long>(FLAGS_random_rig), drawn.Yaml().c_str());
  }
  return 0;
}

}  // namespace lvicalib::cli
