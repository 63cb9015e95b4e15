// End-to-end: the real lvicalib binary on bags written by the tests.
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

TEST(InfoCommand, HelpListsCommandsAndFlags) {
  CliRun top = RunCli("--help");
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.output.find("info"), std::string::npos);
  CliRun info = RunCli("info --help");
  EXPECT_EQ(info.exit_code, 0);
  EXPECT_NE(info.output.find("--lidar-topic"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("--quiet"), std::string::npos);
  CliRun unknown = RunCli("calibrat");
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.output.find("unknown command 'calibrat'"), std::string::npos);
}

TEST(InfoCommand, SummarisesABag) {
  const std::string dir = testing::TempDir("info");
  testing::TestBagSpec spec;
  spec.imu_samples = 2000;  // 5 s at 400 Hz, rotating at 0.5 rad/s: not still
  spec.scans = 20;
  testing::WriteTestBag(dir + "/rec.bag", spec);
  CliRun r = RunCli("info --bag " + dir + "/rec.bag --lidar-topic /os_cloud_node/points");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("/imu  [sensor_msgs/Imu]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("messages 2000 (used 2000)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("mean rate 400.00 Hz"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("time field 't' in ns, relative to the stamp (auto-detected)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("cloud 32x16, 16 rings"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("raw mono8, 40x30"), std::string::npos) << r.output;
  // The test stream never stands still.
  EXPECT_NE(r.output.find("no still start"), std::string::npos) << r.output;
}

TEST(InfoCommand, ChecksConfigsAgainstTheBag) {
  const std::string dir = testing::TempDir("info");
  testing::WriteTestBag(dir + "/rec.bag", testing::TestBagSpec{});
  std::ofstream(dir + "/imu.yaml") << "rostopic: /imu\nupdate_rate: 200\n"
                                      "accelerometer_noise_density: 0.01\n"
                                      "accelerometer_random_walk: 0.001\n"
                                      "gyroscope_noise_density: 0.001\n"
                                      "gyroscope_random_walk: 0.0001\n";
  std::ofstream(dir + "/cam.yaml") << "cam0:\n  camera_model: pinhole\n  intrinsics: [30, 30, 20, 15]\n"
                                      "  distortion_model: radtan\n  distortion_coeffs: [0, 0, 0, 0]\n"
                                      "  resolution: [640, 480]\n  rostopic: /cam0/image_raw\n";
  CliRun r = RunCli("info --bag " + dir + "/rec.bag --imu " + dir + "/imu.yaml --cam " + dir +
                 "/cam.yaml --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("differs from imu.yaml update_rate 200.0 Hz"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("images are 40x30 but camchain resolution is 640x480"), std::string::npos)
      << r.output;
  // A config pointing at a topic that is not there.
  std::ofstream(dir + "/imu2.yaml") << "rostopic: /imu_nope\nupdate_rate: 400\n"
                                       "accelerometer_noise_density: 0.01\n"
                                       "accelerometer_random_walk: 0.001\n"
                                       "gyroscope_noise_density: 0.001\n"
                                       "gyroscope_random_walk: 0.0001\n";
  CliRun missing = RunCli("info --bag " + dir + "/rec.bag --imu " + dir + "/imu2.yaml");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("topic '/imu_nope' (sensor_msgs/Imu) is not in the recording"),
            std::string::npos)
      << missing.output;
  // A broken config.
  std::ofstream(dir + "/imu3.yaml") << "rostopic: /imu\n";
  CliRun broken = RunCli("info --bag " + dir + "/rec.bag --imu " + dir + "/imu3.yaml");
  EXPECT_EQ(broken.exit_code, 1);
  EXPECT_NE(broken.output.find("imu3.yaml: missing key 'update_rate'"), std::string::npos)
      << broken.output;
}

TEST(InfoCommand, StillRecordingAndGapsAreWarned) {
  const std::string dir = testing::TempDir("info");
  {
    auto w = BagWriter::Create(dir + "/still.bag", BagCompression::kNone);
    ASSERT_TRUE(w.ok());
    for (int i = 0; i < 4000; ++i) {
      if (i >= 2000 && i < 2400) continue;  // a 1 s gap
      ImuSample s;
      s.t_ns = testing::kT0 + i * 2500000LL;
      s.omega_I = Eigen::Vector3d(1e-3 * ((i * 7) % 3 - 1), 0, 0);
      s.accel_I = Eigen::Vector3d(0, 0, 9.81 + 1e-2 * ((i * 13) % 5 - 2));
      ASSERT_TRUE((*w)->WriteImu("/imu", "imu", s).ok());
    }
    ASSERT_TRUE((*w)->Close().ok());
  }
  CliRun r = RunCli("info --bag " + dir + "/still.bag");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("the rig is still in 100%"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("gap of 1.00"), std::string::npos) << r.output;
}

TEST(InfoCommand, BadInputExitsNonZeroWithTheFileNamed) {
  const std::string dir = testing::TempDir("info");
  std::ofstream(dir + "/junk.bag") << "junk";
  CliRun r = RunCli("info --bag " + dir + "/junk.bag");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("junk.bag: not a ROS1 bag"), std::string::npos) << r.output;
  CliRun none = RunCli("info");
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.output.find("--bag is required"), std::string::npos);
  CliRun extra = RunCli("info --bag x.bag stray");
  EXPECT_EQ(extra.exit_code, 1);
  EXPECT_NE(extra.output.find("unexpected argument 'stray'"), std::string::npos);
}

TEST(Flags, OutOfRangeValuesAreRefusedWithTheirRange) {
  // The outside probe's flag values, each refused before any work with the
  // flag's name, its value and the valid range.
  const std::string dir = testing::TempDir("flags");
  const std::string calib = "calibrate --bag x.bag --imu imu.yaml --out " + dir + "/o ";
  const std::string detect = "detect --bag x.bag --cam c.yaml --target t.yaml --out " + dir + "/o ";
  struct Case {
    std::string args, expected;
  };
  const std::vector<Case> cases = {
      {calib + "--camera-rate nan", "--camera-rate should be within 0 or [0.01, 1000] Hz (0: every frame), but is 'nan'"},
      {calib + "--camera-rate -5", "--camera-rate should be within 0 or [0.01, 1000]"},
      {calib + "--pixel-sigma nan", "--pixel-sigma should be within [0, 100] px"},
      {calib + "--outer-iterations -1", "--outer-iterations should be within [0, 100]"},
      {calib + "--threads 100000", "--threads should be within [0, 1024]"},
      {calib + "--threads -1", "--threads should be within [0, 1024]"},
      {detect + "--max-rate 1e-300", "--max-rate should be within 0 or [0.01, 1000]"},
      {detect + "--max-rate nan", "--max-rate should be within"},
      {detect + "--max-reproj-px nan", "--max-reproj-px should be within (0, 100] px"},
      {detect + "--overlays -5", "--overlays should be within [0, 1000]"},
      {detect + "--overlays 2147483647", "--overlays should be within [0, 1000]"},
      {"info --bag x.bag --lidar-time-field :ns:relative", "the field name (before the first ':') is empty"},
  };
  for (const auto& c : cases) {
    CliRun r = RunCli(c.args);
    EXPECT_EQ(r.exit_code, 1) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.args << "\n" << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/o")) << "a refused flag must come before any output";
}

}  // namespace
}  // namespace lvicalib
