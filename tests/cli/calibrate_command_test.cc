// End-to-end: simulate the short suite, calibrate it in camera-IMU mode from
// no guess through the real detector and the EKF, compare with the truth.
#include <fstream>

#include <gtest/gtest.h>

#include "cli/cli_runner.h"
#include "io/test_bags.h"
#include "lvicalib/config/ground_truth.h"

namespace lvicalib {
namespace {

using testing::CliRun;
using testing::RunCli;

TEST(CalibrateCommand, CameraImuModeOnTheShortSuite) {
  const std::string dir = testing::TempDir("calibrate");
  const std::string sim = dir + "/sim";
  CliRun s = RunCli("simulate --scenario " + std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/short_test.yaml --out " +
                    sim + " --quiet");
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const std::string args = "--bag " + sim + "/data.bag --cam " + sim + "/camchain.yaml --imu " + sim +
                           "/imu.yaml --target " + sim + "/target.yaml --rig " + sim + "/rig.yaml --out " + dir +
                           "/out --cache-dir none --quiet";
  CliRun c = RunCli("calibrate " + args + " --ground-truth " + sim + "/gt.yaml");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(c.output.find("filtered (camera-imu)"), std::string::npos) << c.output;
  // Read the filtered T_I_C back from results.yaml and compare with gt.yaml.
  std::ifstream in(dir + "/out/results.yaml");
  ASSERT_TRUE(in.good());
  std::string line;
  Eigen::Matrix4d M;
  int row = -1;
  while (std::getline(in, line)) {
    if (line.find("T_I_C:") != std::string::npos) row = 0;
    else if (row >= 0 && row < 4 && line.find("- [") != std::string::npos) {
      const std::string v = line.substr(line.find('[') + 1);
      ASSERT_EQ(std::sscanf(v.c_str(), "%lf, %lf, %lf, %lf", &M(row, 0), &M(row, 1), &M(row, 2), &M(row, 3)), 4);
      ++row;
    }
  }
  ASSERT_EQ(row, 4);
  auto gt = LoadGroundTruth(sim + "/gt.yaml");
  ASSERT_TRUE(gt.ok());
  const PoseError e = ErrorOf(Pose::FromMatrix(M), gt->T_I_C);
  std::printf("calibrate (camera-imu, short suite): %.4f deg, %.2f mm\n", e.rotation_deg, 1e3 * e.translation_m);
  EXPECT_LT(e.rotation_deg, 0.1);
  EXPECT_LT(e.translation_m, 5e-3);
  // Modes not wired yet are refused with a message, not run.
  CliRun joint = RunCli("calibrate " + args + " --mode joint");
  EXPECT_EQ(joint.exit_code, 1);
  EXPECT_NE(joint.output.find("only camera-imu is wired"), std::string::npos) << joint.output;
  CliRun missing = RunCli("calibrate --bag x.bag");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("are required"), std::string::npos);
}

}  // namespace
}  // namespace lvicalib
