#include "commands.h"

#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include <gflags/gflags.h>

#include "log_routing.h"
#include "lvicalib/logging.h"
#include "lvicalib/output_files.h"
#include "lvicalib/progress.h"

DEFINE_bool(quiet, false, "No progress output (progress is also off when stderr is not a TTY).");
DEFINE_bool(verbose, false,
            "Also print the log's INFO lines on the terminal (the log always goes to <out>/lvicalib.log; warnings "
            "and errors are always printed).");

namespace lvicalib::cli {

int RunInfo();
int RunSimulate();
int RunDetect();
int RunCalibrate();
int RunReport();
int RunStudyReport();

const std::vector<Command>& Commands() {
  static const std::vector<Command> kCommands = {
      {"info",
       "Summarise a recording for calibration: rates, gaps, stamps, time fields, warnings.",
       "--bag FILE|DIR [--cam camchain.yaml] [--imu imu.yaml] [--lidar-topic T] [--rig rig.yaml] "
       "[--lidar-time-field name:unit:base]",
       {"bag", "cam", "imu", "lidar_topic", "rig", "lidar_time_field"},
       &RunInfo},
      {"simulate",
       "Simulate a scenario: a ROS1 bag, Kalibr configs, rig YAML and ground truth.",
       "--scenario configs/sim/NAME.yaml --out DIR [--force] [--seed N] [--duration S] [--threads N] "
       "[--camera-offset S] [--lidar-offset S] [--random-rig SEED] [--format ros1|sqlite3|mcap]",
       {"scenario", "out", "force", "seed", "duration", "threads", "camera_offset", "lidar_offset", "random_rig",
        "format"},
       &RunSimulate},
      {"detect",
       "Run the front-ends alone: board corners and poses per frame, LiDAR odometry.",
       "--bag FILE|DIR --cam camchain.yaml --target target.yaml --out DIR [--force] [--lidar-topic T] "
       "[--imu imu.yaml --rig rig.yaml] [--every-nth N] [--max-rate HZ] [--method classic|sb]",
       {"bag", "cam", "target", "out", "force", "lidar_topic", "imu", "rig", "every_nth", "max_rate",
        "max_reproj_px", "method", "cache_dir", "overlays"},
       &RunDetect},
      {"calibrate",
       "Calibrate T_I_L and T_I_C: front-ends, initialization without a guess, the EKF (filtered) and the Ceres "
       "batch (smoothed) with covariances.",
       "--bag FILE|DIR --imu imu.yaml --out DIR [--force] [--cam camchain.yaml --target target.yaml] [--lidar-topic TOPIC] "
       "[--rig rig.yaml] [--mode joint|camera-imu|lidar-imu] [--compare-individual] [--ground-truth gt.yaml] "
       "[--camera-rate HZ] [--pixel-sigma PX] [--no-batch] [--linear-solver sparse_normal_cholesky|sparse_schur] "
       "[--outer-iterations N] [--fixed-time-offsets] [--time-offset-sigma S] [--max-time-offset S] "
       "[--sweep-store-gb GB] [--background-lidar-read=false] [--no-report]",
       {"bag", "cam", "imu", "target", "rig", "lidar_topic", "out", "force", "mode", "compare_individual", "ground_truth",
        "camera_rate", "init_window", "cache_dir", "no_batch", "linear_solver", "outer_iterations", "threads",
        "pixel_sigma", "fixed_time_offsets", "time_offset_sigma", "max_time_offset", "max_gated_share",
        "max_whitened_rms", "max_filter_smoother_sigmas", "plane_noise", "check_covariance", "odometry_drift",
        "batch_scan_pose_reference", "sweep_store_gb", "background_lidar_read", "no_report"},
       &RunCalibrate},
      {"report",
       "Redraw report.html and report.pdf from a finished calibration's folder, without recomputing.",
       "RESULTS_DIR (or --results RESULTS_DIR)",
       {"results"},
       &RunReport,
       "results"},
      {"study-report",
       "Write study.html and study.pdf of a comparison study (tools/study.sh --compare) from its runs.csv.",
       "RUNS_CSV (or --runs RUNS_CSV) [--out DIR (default: the folder of RUNS_CSV)]",
       {"runs", "out"},
       &RunStudyReport,
       "runs"},
  };
  return kCommands;
}

namespace {


void PrintTopHelp() {
  std::cout << "lvicalib: joint extrinsic calibration of a LiDAR, an IMU and a camera.\n\n"
               "Usage: lvicalib <command> [flags]\n\nCommands:\n";
  for (const auto& c : Commands()) {
    std::printf("  %-12s %s\n", c.name, c.summary);
  }
  std::cout << "\nRun 'lvicalib <command> --help' for a command's flags.\n";
}

void PrintFlag(const gflags::CommandLineFlagInfo& f) {
  const std::string def = f.type == "string" ? "\"" + f.default_value + "\"" : f.default_value;
  std::string name = f.name;
  std::replace(name.begin(), name.end(), '_', '-');
  std::printf("  --%-22s %s (default: %s)\n", name.c_str(), f.description.c_str(), def.c_str());
}

void PrintCommandHelp(const Command& c) {
  std::cout << "Usage: lvicalib " << c.name << " " << c.usage << "\n\n" << c.summary << "\n\nFlags:\n";
  for (const auto& name : c.flags) {
    gflags::CommandLineFlagInfo info;
    if (gflags::GetCommandLineFlagInfo(name.c_str(), &info)) PrintFlag(info);
  }
  for (const char* global : {"quiet", "verbose"}) {
    gflags::CommandLineFlagInfo info;
    if (gflags::GetCommandLineFlagInfo(global, &info)) PrintFlag(info);
  }
  std::cout << "  --v N / --logtostderr etc.: glog's flags (--logtostderr: glog's own lines instead)\n";
}

/// Flags set on the command line that belong to another command.
bool CheckFlagOwnership(const Command& c) {
  std::vector<gflags::CommandLineFlagInfo> flags;
  gflags::GetAllFlags(&flags);
  bool ok = true;
  for (const auto& f : flags) {
    if (f.is_default || f.filename.find("src/cli/") == std::string::npos || f.name == "quiet" || f.name == "verbose" ||
        std::find(c.flags.begin(), c.flags.end(), f.name) != c.flags.end()) {
      continue;  // glog's and gflags' own flags are fine anywhere
    }
    std::string name = f.name;
    std::replace(name.begin(), name.end(), '_', '-');
    std::cerr << "lvicalib " << c.name << ": --" << name << " is not a flag of '" << c.name
              << "' (see 'lvicalib " << c.name << " --help')\n";
    ok = false;
  }
  return ok;
}

// The numeric flags' valid ranges. A value outside (NaN included) is refused
// with the flag's name, its value and the range, before any work.
struct FlagRange {
  const char* name;
  double lo, hi;
  bool lo_open;  ///< lo itself excluded
  const char* unit;
  double min_nonzero = 0;  ///< if > 0: 0, or at least this
};
const FlagRange kFlagRanges[] = {
    {"threads", 0, 1024, false, "threads (0: all cores)"},
    {"camera_rate", 0, 1000, false, "Hz (0: every frame)", 0.01},
    {"max_rate", 0, 1000, false, "Hz (0: every frame)", 0.01},
    {"every_nth", 1, 1e6, false, "frames"},
    {"max_reproj_px", 0, 100, true, "px"},
    {"pixel_sigma", 0, 100, false, "px (0: from the detections)"},
    {"overlays", 0, 1000, false, "images"},
    {"init_window", 0, 3600, true, "s"},
    {"outer_iterations", 0, 100, false, "iterations (0: one solve, no re-matching)"},
    {"time_offset_sigma", 0, 10, true, "s"},
    {"max_time_offset", 0, 10, true, "s"},
    {"max_gated_share", 0, 1, false, "(a share)"},
    {"max_whitened_rms", 0, 1e6, true, "(in units of the assumed noise)"},
    {"max_filter_smoother_sigmas", 0, 1e6, true, "sigmas"},
    {"sweep_store_gb", 0, 1e6, false, "GB (0: off)"},
};

bool CheckFlagRanges(const Command& c) {
  bool ok = true;
  for (const FlagRange& r : kFlagRanges) {
    if (std::find(c.flags.begin(), c.flags.end(), r.name) == c.flags.end()) continue;
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(r.name, &info)) continue;
    char* end = nullptr;
    const double v = std::strtod(info.current_value.c_str(), &end);
    const bool parsed = end != info.current_value.c_str() && *end == '\0';
    if (parsed && (r.lo_open ? v > r.lo : v >= r.lo) && v <= r.hi && (v == 0 || v >= r.min_nonzero)) continue;
    std::string name = r.name;
    std::replace(name.begin(), name.end(), '_', '-');
    std::ostringstream range;
    if (r.min_nonzero > 0) range << r.lo << " or ";
    range << (r.lo_open ? "(" : "[") << (r.min_nonzero > 0 ? r.min_nonzero : r.lo) << ", " << r.hi << "]";
    std::cerr << "lvicalib " << c.name << ": --" << name << " should be within " << range.str() << " " << r.unit
              << ", but is '" << info.current_value << "'\n";
    ok = false;
  }
  return ok;
}

}  // namespace

int Main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
      !std::strcmp(argv[1], "help")) {
    PrintTopHelp();
    return argc < 2 ? 1 : 0;
  }
  const Command* command = nullptr;
  for (const auto& c : Commands()) {
    if (argv[1] == std::string(c.name)) command = &c;
  }
  if (command == nullptr) {
    std::cerr << "lvicalib: unknown command '" << argv[1] << "'\n\n";
    PrintTopHelp();
    return 1;
  }
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h") ||
        !std::strcmp(argv[i], "-help")) {
      PrintCommandHelp(*command);
      return 0;
    }
  }
  // Shift so gflags sees "lvicalib <flags...>".
  std::string program = std::string("lvicalib ") + command->name;
  std::vector<char*> args;
  args.push_back(program.data());
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  int n = static_cast<int>(args.size());
  char** a = args.data();
  gflags::SetUsageMessage(std::string("lvicalib ") + command->name + " " + command->usage);
  FLAGS_colorlogtostderr = isatty(STDERR_FILENO) == 1;  // for --logtostderr
  gflags::ParseCommandLineFlags(&n, &a, /*remove_flags=*/true);
  // A command's one positional argument sets its positional flag.
  if (n == 2 && command->positional_flag != nullptr && a[1][0] != '-') {
    gflags::SetCommandLineOption(command->positional_flag, a[1]);
    n = 1;
  }
  if (n > 1) {
    std::cerr << "lvicalib " << command->name << ": unexpected argument '" << a[1]
              << "' (flags take the form --name=value or --name value)\n";
    return 1;
  }
  if (!CheckFlagOwnership(*command) || !CheckFlagRanges(*command)) return 1;
  RouteLogs(FLAGS_verbose);
  google::InitGoogleLogging("lvicalib");
  google::InstallFailureSignalHandler();
  // After glog's handler, which also takes SIGTERM: an interrupt removes the
  // temporary names of unfinished outputs (lvicalib/output_files.h).
  InstallInterruptCleanup();
  Progress::SetQuiet(FLAGS_quiet);
  const int rc = command->run();
  // The results were written (suspect ones too): so is the log.
  if (Status st = FinishLog(rc == 0 || rc == kExitSuspect); !st.ok()) {
    LOG(ERROR) << st.message();
    return 1;
  }
  return rc;
}

}  // namespace lvicalib::cli
