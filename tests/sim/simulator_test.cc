// The guarantees of the simulator's ground truth (issue: Simulator).
#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "io/test_bags.h"
#include "lvicalib/config/camchain.h"
#include "lvicalib/config/ground_truth.h"
#include "lvicalib/config/imu_config.h"
#include "lvicalib/config/rig_config.h"
#include "lvicalib/config/target_config.h"
#include "lvicalib/imu_integration.h"
#include "lvicalib/io/sensor_source.h"
#include "lvicalib/sim/camera_renderer.h"
#include "lvicalib/sim/sensors.h"
#include "lvicalib/sim/simulator.h"

namespace lvicalib::sim {
namespace {

const std::string kConfigs = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/";

Scenario Load(const std::string& name) {
  auto s = LoadScenario(kConfigs + name + ".yaml");
  EXPECT_TRUE(s.ok()) << s.status().message();
  return *s;
}

TEST(RigMotion, DerivativesAreExact) {
  const Scenario s = Load("paper_suite");
  const RigMotion motion(s);
  // Central differences of the analytic pose agree with the analytic rates.
  const double h = 1e-5;
  for (double t : {0.5, 2.7, 3.1, 7.3, 19.9, 41.0}) {
    const RigState x = motion.At(t), xp = motion.At(t + h), xm = motion.At(t - h);
    const Vec3 v_num = (xp.T_W_I.t - xm.T_W_I.t) / (2 * h);
    const Vec3 a_num = (xp.v_W - xm.v_W) / (2 * h);
    const Vec3 w_num = (LogQuat<double>(x.T_W_I.q.conjugate() * xp.T_W_I.q) -
                        LogQuat<double>(x.T_W_I.q.conjugate() * xm.T_W_I.q)) /
                       (2 * h);
    EXPECT_LT((v_num - x.v_W).norm(), 1e-7 * std::max(1.0, x.v_W.norm())) << t;
    EXPECT_LT((a_num - x.a_W).norm(), 1e-6 * std::max(1.0, x.a_W.norm())) << t;
    EXPECT_LT((w_num - x.omega_I).norm(), 1e-7 * std::max(1.0, x.omega_I.norm())) << t;
  }
  // Still start: no motion before static_start_s.
  EXPECT_LT(motion.At(1.0).v_W.norm(), 1e-15);
  EXPECT_LT(motion.At(1.0).omega_I.norm(), 1e-15);
}

TEST(ImuSimulator, NoiseFreeIntegrationReproducesTheTrajectory) {
  Scenario s = Load("paper_suite");
  s.imu.gyroscope_noise_density = s.imu.accelerometer_noise_density = 0;
  s.imu.gyroscope_random_walk = s.imu.accelerometer_random_walk = 0;
  s.imu.initial_gyro_bias.setZero();
  s.imu.initial_accel_bias.setZero();
  s.duration_s = 10.0;
  const Timeline tl(s);
  const RigMotion motion(s);
  ImuSimulator imu(s, tl, motion);
  RigState truth;
  ImuSample prev = imu.Next(&truth);
  NavState x{truth.T_W_I, truth.v_W};
  double max_p = 0, max_r = 0;
  for (int k = 1; k < tl.imu_samples; ++k) {
    const ImuSample m = imu.Next(&truth);
    x = IntegrateImu(x, prev, m, Vec3(0, 0, -s.gravity_m_s2), Vec3::Zero(), Vec3::Zero());
    prev = m;
    max_p = std::max(max_p, (x.T_W_I.t - truth.T_W_I.t).norm());
    max_r = std::max(max_r, AngleBetween(x.T_W_I.q, truth.T_W_I.q));
  }
  RecordProperty("max_position_error_mm", std::to_string(max_p * 1e3));
  std::printf("10 s noise-free IMU integration: max error %.4f mm, %.6f deg\n", max_p * 1e3,
              max_r * 180 / M_PI);
  EXPECT_LT(max_p, 1e-3);
  EXPECT_LT(max_r * 180 / M_PI, 0.01);
}

TEST(ImuSimulator, NoiseHasTheConfiguredDensity) {
  // At rest the measurement spread is density * sqrt(rate).
  Scenario s = Load("paper_suite");
  s.imu.gyroscope_random_walk = s.imu.accelerometer_random_walk = 0;
  s.duration_s = 1.9;  // inside the still start
  const Timeline tl(s);
  const RigMotion motion(s);
  ImuSimulator imu(s, tl, motion);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  for (int k = 0; k < tl.imu_samples; ++k) {
    const ImuSample m = imu.Next();
    sum += m.omega_I;
    sum2 += m.omega_I.cwiseAbs2();
  }
  const int n = tl.imu_samples;
  const Eigen::Vector3d mean = sum / n;
  const Eigen::Vector3d sd = (sum2 / n - mean.cwiseAbs2()).cwiseSqrt();
  const double expected = s.imu.gyroscope_noise_density * std::sqrt(s.imu.rate_hz);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(sd(i), expected, 0.1 * expected);
  EXPECT_LT((mean - s.imu.initial_gyro_bias).norm(), 5 * expected / std::sqrt(n));
}

/// Detected corners ordered like the board frame (row by row along x), with
/// the 180-degree ambiguity resolved by the colour of the corner square
/// (board square (-0.5, -0.5) spacing is black).
bool DetectBoard(const cv::Mat& gray, const Scenario& s, const cv::Mat& K, const cv::Mat& dist,
                 cv::Mat* rvec, cv::Mat* tvec) {
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCornersSB(gray, cv::Size(s.board.cols, s.board.rows), corners,
                                   cv::CALIB_CB_ACCURACY)) {
    return false;
  }
  std::vector<cv::Point3f> object;
  for (int j = 0; j < s.board.rows; ++j)
    for (int i = 0; i < s.board.cols; ++i)
      object.emplace_back(i * s.board.spacing_m, j * s.board.spacing_m, 0.0f);
  for (int attempt = 0; attempt < 2; ++attempt) {
    cv::solvePnP(object, corners, K, dist, *rvec, *tvec, false, cv::SOLVEPNP_ITERATIVE);
    std::vector<cv::Point3f> probe = {cv::Point3f(-0.5f * s.board.spacing_m, -0.5f * s.board.spacing_m, 0)};
    std::vector<cv::Point2f> uv;
    cv::projectPoints(probe, *rvec, *tvec, K, dist, uv);
    const int u = cvRound(uv[0].x), v = cvRound(uv[0].y);
    if (u >= 0 && v >= 0 && u < gray.cols && v < gray.rows && gray.at<uint8_t>(v, u) < 128) {
      return true;
    }
    std::reverse(corners.begin(), corners.end());
  }
  return false;
}

TEST(CameraRenderer, DetectorAndPnPRecoverTheTrueBoardPose) {
  const Scenario s = Load("paper_suite");
  const Timeline tl(s);
  const RigMotion motion(s);
  const Scene scene(s);
  const CameraRenderer renderer(s, scene);
  const PinholeIntrinsics& k = s.camera.intrinsics;
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fu, 0, k.cu, 0, k.fv, k.cv, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 4) << k.coeffs[0], k.coeffs[1], k.coeffs[2], k.coeffs[3]);
  int frames = 0, detected = 0;
  double sum_t = 0, sum_r = 0, max_t = 0;
  for (int j = 0; j < tl.images; j += 90) {  // 20 frames over the 60 s
    const Pose T_W_C = motion.At(tl.ImageTime(j)).T_W_I * s.T_I_C();
    const Image img = renderer.Render(T_W_C, FrameSeed(s.seed, 2, j));
    const cv::Mat gray(img.height, img.width, CV_8UC1, const_cast<uint8_t*>(img.data.data()));
    ++frames;
    cv::Mat rvec, tvec;
    if (!DetectBoard(gray, s, K, dist, &rvec, &tvec)) continue;
    ++detected;
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    Mat3 R_C_B;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R_C_B(r, c) = R.at<double>(r, c);
    const Pose est(R_C_B, Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
    const Pose truth = T_W_C.Inverse() * scene.T_W_B();
    const double et = (est.t - truth.t).norm();
    const double er = AngleBetween(est.q, truth.q) * 180 / M_PI;
    sum_t += et;
    sum_r += er;
    max_t = std::max(max_t, et);
  }
  const double rate = static_cast<double>(detected) / frames;
  std::printf("rendered frames: %d, detected %d (%.0f%%); PnP mean error %.3f mm, %.4f deg; max %.3f mm\n",
              frames, detected, 100 * rate, 1e3 * sum_t / detected, sum_r / detected, 1e3 * max_t);
  ASSERT_GT(detected, 0);
  EXPECT_GE(rate, 0.8);
  EXPECT_LT(sum_t / detected, 1e-3);
  EXPECT_LT(sum_r / detected, 0.05);
}

double PlaneResidualRms(const SimScan& sim, const Scenario& s, const RigMotion& motion,
                        const Scene& scene, bool per_point_time, int* count) {
  // Along-ray distance from each board point to the true board plane.
  const Pose T_B_W = scene.T_W_B().Inverse();
  const Pose T_I_L = s.T_I_L();
  const Pose T_W_L0 = motion.At(sim.start_s).T_W_I * T_I_L;
  double sum = 0;
  *count = 0;
  for (size_t i = 0; i < sim.scan.points.size(); ++i) {
    if (sim.hit[i] != SurfaceKind::kBoard) continue;
    const LidarPoint& p = sim.scan.points[i];
    const Pose T_W_L =
        per_point_time ? motion.At(sim.start_s + p.dt_ns * 1e-9).T_W_I * T_I_L : T_W_L0;
    const Vec3 p_L = p.p_L.cast<double>();
    const Vec3 o_B = T_B_W * T_W_L.t;
    const Vec3 q_B = T_B_W * (T_W_L * p_L);
    const Vec3 ray_B = (q_B - o_B).normalized();
    sum += std::pow(q_B.z() / ray_B.z(), 2);
    ++*count;
  }
  return std::sqrt(sum / std::max(1, *count));
}

TEST(LidarSimulator, BoardPointsLieOnTheBoardAtTheirFiringTimes) {
  const Scenario s = Load("paper_suite");
  const Timeline tl(s);
  const RigMotion motion(s);
  const Scene scene(s);
  double rms_sum = 0, rms_one_pose_sum = 0;
  int scans = 0;
  for (int k = 40; k < tl.scans; k += 50) {  // moving part of the recording
    const SimScan sim = SimulateLidarScan(s, tl, motion, scene, k);
    int n = 0, n1 = 0;
    const double rms = PlaneResidualRms(sim, s, motion, scene, true, &n);
    const double rms_one = PlaneResidualRms(sim, s, motion, scene, false, &n1);
    if (n < 50) continue;
    rms_sum += rms;
    rms_one_pose_sum += rms_one;
    ++scans;
  }
  ASSERT_GE(scans, 8);
  const double rms = rms_sum / scans, rms_one = rms_one_pose_sum / scans;
  std::printf("board points on the plane: RMS %.2f mm with per-point poses, %.2f mm with one "
              "pose per scan (range noise %.1f mm), %d scans\n",
              rms * 1e3, rms_one * 1e3, s.lidar.range_noise_m * 1e3, scans);
  EXPECT_NEAR(rms, s.lidar.range_noise_m, 0.2 * s.lidar.range_noise_m);
  EXPECT_GT(rms_one, 2.0 * rms);  // the motion distortion is really there
}

TEST(LidarSimulator, OrganizedOusterCloudHasZeroNoReturns) {
  const Scenario s = Load("short_test");
  const Timeline tl(s);
  const RigMotion motion(s);
  const Scene scene(s);
  const SimScan sim = SimulateLidarScan(s, tl, motion, scene, 3);
  const size_t cells = static_cast<size_t>(s.lidar.beams) * s.lidar.columns;
  const double missing = 1.0 - static_cast<double>(sim.scan.points.size()) / cells;
  EXPECT_NEAR(missing, s.lidar.dropout, 0.005);
}

class SimulatedBag : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") +
                           "/lvicalib_sim_test_" + std::to_string(getpid()));
    std::system(("rm -rf " + *dir_).c_str());
    auto s = LoadScenario(kConfigs + "short_test.yaml");
    ASSERT_TRUE(s.ok());
    for (const char* run : {"a", "b"}) {
      SimulateOptions o;
      o.out_dir = *dir_ + "/" + run;
      o.duration_s = 4.0;
      o.progress = false;
      auto r = Simulate(*s, o);
      ASSERT_TRUE(r.ok()) << r.status().message();
    }
    SimulateOptions o;
    o.out_dir = *dir_ + "/seed2";
    o.duration_s = 4.0;
    o.seed = 2;
    o.progress = false;
    ASSERT_TRUE(Simulate(*s, o).ok());
  }
  static void TearDownTestSuite() {
    std::system(("rm -rf " + *dir_).c_str());
    delete dir_;
  }
  static std::string* dir_;
};
std::string* SimulatedBag::dir_ = nullptr;

TEST_F(SimulatedBag, SameSeedGivesByteIdenticalBags) {
  EXPECT_EQ(std::system(("cmp -s " + *dir_ + "/a/data.bag " + *dir_ + "/b/data.bag").c_str()), 0);
  EXPECT_EQ(std::system(("cmp -s " + *dir_ + "/a/gt_trajectory.csv " + *dir_ + "/b/gt_trajectory.csv").c_str()), 0);
  EXPECT_NE(std::system(("cmp -s " + *dir_ + "/a/data.bag " + *dir_ + "/seed2/data.bag").c_str()), 0);
}

TEST_F(SimulatedBag, ReadBackByTheProjectReaderWithItsConfigs) {
  const std::string d = *dir_ + "/a";
  auto src = OpenBag(d + "/data.bag");
  ASSERT_TRUE(src.ok()) << src.status().message();
  const Scenario s = Load("short_test");
  StreamRequest req;
  req.imu_topic = s.imu.topic;
  req.lidar_topic = s.lidar.topic;
  req.camera_topics = {s.camera.topic};
  int imu = 0, scans = 0, images = 0;
  int64_t last_imu = 0;
  StreamHandlers h;
  h.on_imu = [&](const ImuSample& m) { ++imu; last_imu = m.t_ns; };
  h.on_scan = [&](LidarScan&& sc) {
    ++scans;
    EXPECT_EQ(sc.height, 32u);
    EXPECT_GT(sc.points.size(), 32u * 512u * 9 / 10);
  };
  h.on_image = [&](ImageMessage&& m) {
    ++images;
    EXPECT_EQ(m.width, 800u);
  };
  StreamReport report;
  ASSERT_TRUE((*src)->Read(req, h, &report).ok());
  EXPECT_EQ(imu, 1601);
  EXPECT_EQ(scans, 39);
  EXPECT_EQ(images, 60);
  EXPECT_EQ(report.lidar_time_used.name, "t");
  EXPECT_EQ(last_imu, 1700000000LL * kNsPerSecond + 4 * kNsPerSecond);
  // The written configs load, name the bag's topics, and the ground truth
  // reads back to the scenario's values.
  auto gt = LoadGroundTruth(d + "/gt.yaml");
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  EXPECT_LT(ErrorOf(gt->T_I_L, s.T_I_L()).rotation_deg, 1e-9);
  EXPECT_LT(ErrorOf(gt->T_I_C, s.T_I_C()).translation_m, 1e-12);
  EXPECT_LT((gt->T_W_B.t - Scene(s).T_W_B().t).norm(), 1e-12);
  EXPECT_EQ(gt->initial_accel_bias, s.imu.initial_accel_bias);
  EXPECT_EQ(gt->gravity_W, Vec3(0, 0, -s.gravity_m_s2));
  auto chain = LoadCameraChain(d + "/camchain.yaml");
  ASSERT_TRUE(chain.ok()) << chain.status().message();
  EXPECT_EQ(chain->cameras[0].rostopic, s.camera.topic);
  EXPECT_FALSE(chain->cameras[0].T_C_I.has_value());  // no initial guess
  EXPECT_DOUBLE_EQ(chain->cameras[0].intrinsics.fu, s.camera.intrinsics.fu);
  auto imu_cfg = LoadImuConfig(d + "/imu.yaml");
  ASSERT_TRUE(imu_cfg.ok()) << imu_cfg.status().message();
  EXPECT_DOUBLE_EQ(imu_cfg->gyroscope_noise_density, s.imu.gyroscope_noise_density);
  auto target = LoadTargetConfig(d + "/target.yaml");
  ASSERT_TRUE(target.ok()) << target.status().message();
  EXPECT_EQ(target->cols, s.board.cols);
  auto rig = LoadRigConfig(d + "/rig.yaml");
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  EXPECT_EQ(rig->lidar_topic, s.lidar.topic);
  ASSERT_TRUE(rig->board_extent_m.has_value());
  EXPECT_NEAR((*rig->board_extent_m)[1], Scene(s).board_x_max(), 1e-12);
}

TEST_F(SimulatedBag, ReadBackByPythonRosbag) {
  const std::string cmd = std::string(LVICALIB_DEBIAN_PYTHON) + " " + LVICALIB_SOURCE_DIR +
                          "/tests/data/count_bag.py " + *dir_ + "/a/data.bag > " + *dir_ +
                          "/counts.txt";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(*dir_ + "/counts.txt");
  std::string counts((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(counts.find("/vectornav/imu sensor_msgs/Imu 1601"), std::string::npos) << counts;
  EXPECT_NE(counts.find("/os_cloud_node/points sensor_msgs/PointCloud2 39 512x32 t"), std::string::npos)
      << counts;
  EXPECT_NE(counts.find("/camera/image_raw sensor_msgs/Image 60 800x600 mono8"), std::string::npos)
      << counts;
}

TEST(Simulate, BadScenarioAndOutputAreClearErrors) {
  const std::string dir = testing::TempDir("simbad");
  std::ofstream(dir + "/s.yaml") << "name: x\nduration_s: -3\n";
  auto s = LoadScenario(dir + "/s.yaml");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("duration_s"), std::string::npos) << s.status().message();
  std::string text;
  {
    std::ifstream in(kConfigs + "short_test.yaml");
    text.assign((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  std::string typo = text;
  typo.replace(typo.find("range_noise_m"), 13, "range_nois_m");
  std::ofstream(dir + "/typo.yaml") << typo;
  auto t = LoadScenario(dir + "/typo.yaml");
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("unknown key 'lidar.range_nois_m'"), std::string::npos);
  // An output path under a file fails before anything is written.
  std::ofstream(dir + "/file") << "x";
  SimulateOptions o;
  o.out_dir = dir + "/file/out";
  o.progress = false;
  auto r = Simulate(Load("short_test"), o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("cannot create the output folder"), std::string::npos)
      << r.status().message();
}

}  // namespace
}  // namespace lvicalib::sim

namespace lvicalib::sim {
namespace {

TEST(Scenario, EveryShippedScenarioLoads) {
  for (const char* name : {"paper_suite", "short_test", "vlp16", "low_excitation"}) {
    auto s = LoadScenario(kConfigs + name + ".yaml");
    ASSERT_TRUE(s.ok()) << s.status().message();
    EXPECT_EQ(s->name, name);
    // Non-trivial extrinsics: tens of degrees, 5-30 cm.
    EXPECT_GT(LogQuat<double>(s->T_I_L().q).norm() * 180 / M_PI, 10.0) << name;
    EXPECT_GT(LogQuat<double>(s->T_I_C().q).norm() * 180 / M_PI, 10.0) << name;
    EXPECT_GT(s->T_I_L().t.norm(), 0.05);
    EXPECT_LT(s->T_I_L().t.norm(), 0.30);
    EXPECT_GT(s->T_I_C().t.norm(), 0.05);
    EXPECT_LT(s->T_I_C().t.norm(), 0.30);
  }
}

}  // namespace
}  // namespace lvicalib::sim
