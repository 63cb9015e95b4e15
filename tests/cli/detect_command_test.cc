// End-to-end: lvicalib simulate, then lvicalib detect on its output.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "cli/cli_runner.h"
#include "io/test_bags.h"

namespace lvicalib {
namespace {

using testing::CliRun;
using testing::RunCli;

std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(DetectCommand, SimulateThenDetectWritesEveryOutput) {
  const std::string dir = testing::TempDir("detect");
  const std::string sim = dir + "/sim";
  CliRun s = RunCli("simulate --scenario " + std::string(LVICALIB_SOURCE_DIR) +
                    "/configs/sim/short_test.yaml --out " + sim + " --duration 5 --quiet");
  ASSERT_EQ(s.exit_code, 0) << s.output;
  // A rig with a rough T_I_L prior from the ground truth, for deskewing.
  std::ifstream gt(sim + "/gt.yaml");
  std::string line, rpy_xyz;
  while (std::getline(gt, line))
    if (line.rfind("rpy_xyz_I_L:", 0) == 0) rpy_xyz = line.substr(line.find('[') + 1);
  double v[6];
  ASSERT_EQ(std::sscanf(rpy_xyz.c_str(), "%lf, %lf, %lf, %lf, %lf, %lf", v, v + 1, v + 2, v + 3, v + 4, v + 5), 6);
  {
    std::ifstream rig(sim + "/rig.yaml");
    std::ofstream out(sim + "/rig_prior.yaml");
    out << rig.rdbuf() << "priors:\n  T_I_L:\n    rpy_deg: [" << v[0] + 0.5 << ", " << v[1] << ", " << v[2] - 0.5
        << "]\n    xyz_m: [" << v[3] + 0.01 << ", " << v[4] << ", " << v[5] << "]\n"
        << "    sigma_rpy_deg: [2, 2, 2]\n    sigma_xyz_m: [0.05, 0.05, 0.05]\n";
  }
  const std::string out = dir + "/out";
  CliRun d = RunCli("detect --bag " + sim + "/data.bag --cam " + sim + "/camchain.yaml --target " + sim +
                    "/target.yaml --out " + out + " --lidar-topic /os_cloud_node/points --imu " + sim +
                    "/imu.yaml --rig " + sim + "/rig_prior.yaml --cache-dir " + dir + "/cache --quiet");
  ASSERT_EQ(d.exit_code, 0) << d.output;
  EXPECT_NE(d.output.find("75 frames, accepted 75"), std::string::npos) << d.output;
  EXPECT_NE(d.output.find("49 scans, 49 matched"), std::string::npos) << d.output;
  const auto corners = Lines(out + "/corners.csv");
  ASSERT_FALSE(corners.empty());
  EXPECT_EQ(corners[0], "stamp_ns,corner_id,u,v");
  EXPECT_EQ(corners.size(), 1u + 75u * 88u);
  const auto poses = Lines(out + "/board_poses.csv");
  EXPECT_EQ(poses[0], "stamp_ns,reproj_rms_px,tx,ty,tz,qx,qy,qz,qw");
  EXPECT_EQ(poses.size(), 76u);
  const auto odom = Lines(out + "/lidar_odometry.csv");
  EXPECT_EQ(odom[1], "stamp_ns,tx,ty,tz,qx,qy,qz,qw,fitness");
  EXPECT_EQ(odom.size(), 2u + 49u);
  std::ifstream overlay(out + "/overlay_" + poses[1].substr(0, poses[1].find(',')) + ".png");
  EXPECT_TRUE(overlay.good());
  // Second run into the same folder: refused without --force, and nothing
  // in it is touched.
  std::ofstream(out + "/notes.txt") << "the user's notes";
  const std::string second = "detect --bag " + sim + "/data.bag --cam " + sim + "/camchain.yaml --target " + sim +
                             "/target.yaml --out " + out + " --cache-dir " + dir + "/cache --quiet";
  const auto corners_before = Lines(out + "/corners.csv");
  CliRun refused = RunCli(second);
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_NE(refused.output.find(out + ": the output folder is not empty"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("--force"), std::string::npos) << refused.output;
  EXPECT_EQ(Lines(out + "/corners.csv"), corners_before);
  // With --force: the detections come from the cache, the command's own
  // files are replaced, and the user's file stays.
  CliRun again = RunCli(second + " --force");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("(from cache)"), std::string::npos) << again.output;
  EXPECT_EQ(Lines(out + "/notes.txt"), std::vector<std::string>{"the user's notes"});
  EXPECT_EQ(Lines(out + "/corners.csv").size(), corners_before.size());
  for (const auto& e : std::filesystem::directory_iterator(out)) {
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
  }
}

TEST(SimulateCommand, RefusesToOverwriteAUsersFilesAndLeavesNothingWhenInterrupted) {
  const std::string dir = testing::TempDir("simulate_out");
  const std::string scenario = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/short_test.yaml";
  // The outside probe's case: a user's data.bag in --out.
  std::filesystem::create_directories(dir + "/user");
  std::ofstream(dir + "/user/data.bag") << "the user's recording";
  CliRun s = RunCli("simulate --scenario " + scenario + " --out " + dir + "/user --duration 2 --quiet");
  EXPECT_EQ(s.exit_code, 1) << s.output;
  EXPECT_NE(s.output.find(dir + "/user: the output folder is not empty (1 entries: data.bag)"), std::string::npos)
      << s.output;
  EXPECT_EQ(Lines(dir + "/user/data.bag"), std::vector<std::string>{"the user's recording"});

  // A write that fails (here a file-size limit, which fails like a full
  // disk: tmpfs needs privileges): a clear error naming the file, exit 1,
  // and nothing left behind. The bag writer used to end the process from a
  // destructor (rosbag::BagIOException) and leave its partial files.
  const std::string sh = "sh -c 'ulimit -f 2000 && exec " + std::string(LVICALIB_BINARY) + " simulate --scenario " +
                         scenario + " --out " + dir + "/capped --duration 2 --quiet' 2>&1";
  FILE* pipe = popen(sh.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string capped_out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof(buf), pipe)) capped_out.append(buf, n);
  const int capped_status = pclose(pipe);
  EXPECT_TRUE(WIFEXITED(capped_status) && WEXITSTATUS(capped_status) == 1) << capped_out;
  EXPECT_NE(capped_out.find("/capped/data.bag.partial-"), std::string::npos) << capped_out;
  EXPECT_NE(capped_out.find("cannot write: File too large"), std::string::npos) << capped_out;
  std::vector<std::string> capped_left;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/capped")) {
    capped_left.push_back(e.path().filename().string());
  }
  EXPECT_TRUE(capped_left.empty()) << capped_left.front();

  // SIGINT and SIGTERM while the bag is being written: no file stays, partial
  // or final, and the signal ends the process.
  for (int sig : {SIGINT, SIGTERM}) {
    const std::string out = dir + "/sig" + std::to_string(sig);
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      execl(LVICALIB_BINARY, LVICALIB_BINARY, "simulate", "--scenario", scenario.c_str(), "--out", out.c_str(),
            "--duration", "30", "--quiet", static_cast<char*>(nullptr));
      _exit(127);
    }
    bool writing = false;
    for (int i = 0; i < 600 && !writing; ++i) {
      usleep(50000);
      std::error_code ec;
      for (const auto& e : std::filesystem::directory_iterator(out, ec)) {
        if (e.path().filename().string().rfind("data.bag.partial-", 0) == 0 && e.file_size(ec) > 0) writing = true;
      }
    }
    ASSERT_TRUE(writing) << "the simulation never started writing " << out;
    kill(pid, sig);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << "exit status " << status;
    std::vector<std::string> left;
    for (const auto& e : std::filesystem::directory_iterator(out)) left.push_back(e.path().filename().string());
    EXPECT_TRUE(left.empty()) << "left after signal " << sig << ": " << (left.empty() ? "" : left.front());
  }
}

TEST(DetectCommand, BadArgumentsAndAmbiguousBoards) {
  const std::string dir = testing::TempDir("detect_bad");
  CliRun none = RunCli("detect --bag x.bag");
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.output.find("--bag, --cam, --target and --out are required"), std::string::npos);
  testing::WriteTestBag(dir + "/t.bag", testing::TestBagSpec{});
  std::ofstream(dir + "/cam.yaml") << "cam0:\n  camera_model: pinhole\n  intrinsics: [30, 30, 20, 15]\n"
                                      "  distortion_model: none\n  resolution: [40, 30]\n"
                                      "  rostopic: /cam0/image_raw\n";
  // A square board is refused (alike under 90 degrees); one with cols +
  // rows even is taken (its order is resolved across frames).
  std::ofstream(dir + "/t6x6.yaml") << "target_type: checkerboard\ntargetCols: 6\ntargetRows: 6\n"
                                       "rowSpacingMeters: 0.05\ncolSpacingMeters: 0.05\n";
  CliRun amb = RunCli("detect --bag " + dir + "/t.bag --cam " + dir + "/cam.yaml --target " + dir +
                      "/t6x6.yaml --out " + dir + "/o");
  EXPECT_EQ(amb.exit_code, 1);
  EXPECT_NE(amb.output.find("looks the same turned by 90 degrees"), std::string::npos) << amb.output;
  std::ofstream(dir + "/t7x6.yaml") << "target_type: checkerboard\ntargetCols: 7\ntargetRows: 6\n"
                                       "rowSpacingMeters: 0.05\ncolSpacingMeters: 0.05\n";
  // No board anywhere in the test images: not fatal, a warning.
  CliRun noboard = RunCli("detect --bag " + dir + "/t.bag --cam " + dir + "/cam.yaml --target " + dir +
                          "/t7x6.yaml --out " + dir + "/o --cache-dir none");
  EXPECT_EQ(noboard.exit_code, 0) << noboard.output;
  EXPECT_NE(noboard.output.find("no_board 20"), std::string::npos) << noboard.output;
  EXPECT_NE(noboard.output.find("no frame with an accepted board"), std::string::npos) << noboard.output;
}

}  // namespace
}  // namespace lvicalib
