// The library entry point, in process: Calibrate on the simulated short
// suite against its truth, and its refusals.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "cli/cli_runner.h"
#include "io/test_bags.h"
#include "lvicalib/calib/calibrate.h"
#include "lvicalib/config/camchain.h"
#include "lvicalib/config/ground_truth.h"
#include "lvicalib/config/imu_config.h"
#include "lvicalib/config/rig_config.h"
#include "lvicalib/config/target_config.h"
#include "lvicalib/io/sensor_source.h"

namespace lvicalib {
namespace {

const std::string kShort = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/short_test.yaml";

// The short suite, simulated once for the file's tests, and its inputs.
struct Suite {
  std::string dir;
  std::unique_ptr<SensorSource> source;
  CameraChain chain;
  BoardTarget target;
  CalibrationInputs inputs;
};

Suite* TheSuite() {
  static Suite* suite = [] {
    auto* s = new Suite;
    s->dir = testing::SharedTempDir("calibrate_lib");
    const auto run = testing::RunCli("simulate --scenario " + kShort + " --out " + s->dir + " --quiet");
    EXPECT_EQ(run.exit_code, 0) << run.output;
    auto source = OpenRecording(s->dir + "/data.bag");
    auto chain = LoadCameraChain(s->dir + "/camchain.yaml");
    auto target = LoadTargetConfig(s->dir + "/target.yaml");
    auto imu = LoadImuConfig(s->dir + "/imu.yaml");
    auto rig = LoadRigConfig(s->dir + "/rig.yaml");
    auto truth = LoadGroundTruth(s->dir + "/gt.yaml");
    EXPECT_TRUE(source.ok() && chain.ok() && target.ok() && imu.ok() && rig.ok() && truth.ok());
    if (!(source.ok() && chain.ok() && target.ok() && imu.ok() && rig.ok() && truth.ok())) return s;
    s->source = std::move(source).value();
    s->chain = *chain;
    s->target = *target;
    CalibrationInputs& in = s->inputs;
    in.source = s->source.get();
    in.imu = *imu;
    in.rig = *rig;
    in.camera = &s->chain.cameras.front();
    in.camchain_path = s->chain.path;
    in.target = &s->target;
    in.camera_topic = s->chain.cameras.front().rostopic;
    in.lidar_topic = rig->lidar_topic;
    in.truth = *truth;
    return s;
  }();
  return suite;
}

CalibrationOptions QuietOptions() {
  CalibrationOptions o;
  o.progress = false;
  return o;
}

TEST(Calibrate, JointOnTheShortSuiteInProcess) {
  Suite* s = TheSuite();
  ASSERT_NE(s->inputs.source, nullptr);
  CalibrationOptions o = QuietOptions();
  std::vector<std::string> notes;
  o.on_note = [&](const std::string& line) { notes.push_back(line); };
  auto r = Calibrate(s->inputs, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_TRUE(r->report.smoothed.has_value());
  const BatchSolution& sm = *r->report.smoothed;
  const GroundTruth& gt = *s->inputs.truth;
  const PoseError e_C = ErrorOf(sm.T_I_C, gt.T_I_C), e_L = ErrorOf(sm.T_I_L, gt.T_I_L);
  std::printf("in-process joint smoothed, short suite: T_I_C %.4f deg %.2f mm, T_I_L %.4f deg %.2f mm\n",
              e_C.rotation_deg, 1e3 * e_C.translation_m, e_L.rotation_deg, 1e3 * e_L.translation_m);
  // The bounds of the CLI's test on the same suite (calibrate_command_test).
  EXPECT_LT(e_C.rotation_deg, 0.05);
  EXPECT_LT(e_C.translation_m, 3e-3);
  EXPECT_LT(e_L.rotation_deg, 0.05);
  EXPECT_LT(e_L.translation_m, 4e-3);
  // The truth inside 3 sigma of the smoothed covariance, every DoF.
  ASSERT_TRUE(sm.covariance_ok);
  const Vec6 d_C = Minus(gt.T_I_C, sm.T_I_C), d_L = Minus(gt.T_I_L, sm.T_I_L);
  for (int i = 0; i < 6; ++i) {
    EXPECT_LE(std::abs(d_C(i)), 3 * std::sqrt(sm.covariance(i, i))) << "T_I_C DoF " << i;
    EXPECT_LE(std::abs(d_L(i)), 3 * std::sqrt(sm.covariance(6 + i, 6 + i))) << "T_I_L DoF " << i;
  }
  // The information bound at the truth (gt_trajectory.csv beside gt.yaml).
  // At the true states the IMU's residuals are the simulated sensor noise,
  // drawn with the densities of imu.yaml: their variance scale is 1 up to
  // the preintegration's approximations (a wrong frame or clock in the truth
  // put it in the thousands). The estimate's error is within a few bound
  // sigmas on every DoF: a bound too small by a lost scale fails that.
  ASSERT_TRUE(sm.bound.has_value());
  ASSERT_TRUE(sm.bound->ok) << sm.bound->failure;
  EXPECT_NEAR(sm.bound->imu, 1.0, 0.2);
  EXPECT_NEAR(sm.bound->bias_walk, 1.0, 0.3);
  EXPECT_GT(sm.bound->corners, 0.05);
  EXPECT_LT(sm.bound->corners, 4.0);
  EXPECT_GT(sm.bound->scan_rotation, 0.0);
  EXPECT_GT(sm.bound->scan_translation, 0.0);
  Eigen::Matrix<double, 14, 1> e;
  e << d_C, d_L, gt.dt_I_C_s - sm.dt_I_C_s, gt.dt_I_L_s - sm.dt_I_L_s;
  for (int i = 0; i < 14; ++i) {
    const double sigma = std::sqrt(sm.bound->covariance(i, i));
    EXPECT_TRUE(std::isfinite(sigma) && sigma > 0) << "DoF " << i;
    EXPECT_LE(std::abs(e(i)), 6 * sigma) << "DoF " << i << ": error " << e(i) << ", bound sigma " << sigma;
    // The bound is the best the observations allow: the covariance the
    // batch reports is not far below it.
    EXPECT_GE(std::sqrt(sm.covariance_with_offsets(i, i)), 0.5 * sigma) << "DoF " << i;
  }
  // What it said, the stages it timed, the settings it echoes.
  auto said = [&](const std::string& what) {
    for (const auto& n : notes) {
      if (n.find(what) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(said("corner noise: ")) << notes.size();
  EXPECT_TRUE(said("filter (joint): "));
  EXPECT_TRUE(said("batch (joint): "));
  std::vector<std::string> stages;
  for (const auto& [name, t] : r->stages_s) {
    stages.push_back(name);
    EXPECT_GE(t, 0.0) << name;
  }
  for (const char* stage : {"imu_read", "camera", "lidar_read", "lidar_init", "filter_joint", "batch_joint"}) {
    EXPECT_NE(std::find(stages.begin(), stages.end(), stage), stages.end()) << stage;
  }
  EXPECT_GT(r->wall_s, 0.0);
  EXPECT_NE(r->report.estimation_settings_yaml.find("  filter:\n"), std::string::npos);
  EXPECT_NE(r->report.estimation_settings_yaml.find("    gate_probability: 0.999\n"), std::string::npos);
  EXPECT_FALSE(r->filter.nodes.empty());
}

// The batch with the map's drift as a state (BatchOptions::scan_pose_drift,
// off by default): it runs end to end on the same suite, fits its four
// scales to the residuals (positive, the white ones of the order of the
// matcher's covariance), and its solution stays within the default's
// accuracy bounds.
TEST(Calibrate, ScanPoseDriftModelOnTheShortSuite) {
  Suite* s = TheSuite();
  ASSERT_NE(s->inputs.source, nullptr);
  CalibrationOptions o = QuietOptions();
  o.batch_options.scan_pose_drift = true;
  auto r = Calibrate(s->inputs, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_TRUE(r->report.smoothed.has_value());
  const BatchSolution& sm = *r->report.smoothed;
  ASSERT_TRUE(sm.scan_drift.used);
  std::printf("drift model, short suite: white %.3f rotation %.3f translation, drift %.4f %.4f a sweep\n",
              sm.scan_drift.white_rotation, sm.scan_drift.white_translation, sm.scan_drift.drift_rotation,
              sm.scan_drift.drift_translation);
  for (double v : {sm.scan_drift.white_rotation, sm.scan_drift.white_translation}) {
    EXPECT_GT(v, 0.1);
    EXPECT_LT(v, 10.0);
  }
  EXPECT_GT(sm.scan_drift.drift_rotation, 0.0);
  EXPECT_GT(sm.scan_drift.drift_translation, 0.0);
  const GroundTruth& gt = *s->inputs.truth;
  const PoseError e_C = ErrorOf(sm.T_I_C, gt.T_I_C), e_L = ErrorOf(sm.T_I_L, gt.T_I_L);
  std::printf("drift model joint smoothed: T_I_C %.4f deg %.2f mm, T_I_L %.4f deg %.2f mm\n", e_C.rotation_deg,
              1e3 * e_C.translation_m, e_L.rotation_deg, 1e3 * e_L.translation_m);
  EXPECT_LT(e_C.rotation_deg, 0.05);
  EXPECT_LT(e_C.translation_m, 3e-3);
  EXPECT_LT(e_L.rotation_deg, 0.05);
  EXPECT_LT(e_L.translation_m, 4e-3);
  ASSERT_TRUE(sm.covariance_ok);
  // The bound at the truth then carries the drift too.
  ASSERT_TRUE(sm.bound.has_value());
  EXPECT_TRUE(sm.bound->ok) << sm.bound->failure;
  // The previous-sweep reference has no walk from the first sweep: refused.
  o.batch_options.scan_pose_reference = ScanPoseReference::kPreviousScan;
  auto refused = Calibrate(s->inputs, o);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("batch.scan_pose_drift needs batch.scan_pose_reference first"),
            std::string::npos)
      << refused.status().message();
}

TEST(Calibrate, RefusesWithTheCauseAndTheFigures) {
  Suite* s = TheSuite();
  ASSERT_NE(s->inputs.source, nullptr);
  {
    CalibrationOptions o = QuietOptions();
    o.min_accepted_frames = 100000;
    auto r = Calibrate(s->inputs, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("frames show the board: the camera cannot be calibrated"),
              std::string::npos)
        << r.status().message();
    EXPECT_NE(r.status().message().find(s->inputs.camera_topic), std::string::npos) << r.status().message();
  }
  {
    CalibrationInputs in = s->inputs;
    in.lidar_topic.clear();
    auto r = Calibrate(in, QuietOptions());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("LiDAR topic"), std::string::npos) << r.status().message();
  }
  {
    CalibrationInputs in;
    auto r = Calibrate(in, QuietOptions());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("source"), std::string::npos) << r.status().message();
  }
}

}  // namespace
}  // namespace lvicalib
