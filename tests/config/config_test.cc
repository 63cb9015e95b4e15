#include <chrono>
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "io/test_bags.h"
#include "lvicalib/config/camchain.h"
#include "lvicalib/config/ground_truth.h"
#include "lvicalib/config/imu_config.h"
#include "lvicalib/config/rig_config.h"
#include "lvicalib/config/target_config.h"

namespace lvicalib {
namespace {

std::string Write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// Kalibr's documented camchain example (kalibr wiki, yaml formats).
const char* kCamchain = R"(cam0:
  camera_model: pinhole
  intrinsics: [461.629, 460.152, 362.680, 246.049]
  distortion_model: radtan
  distortion_coeffs: [-0.27695497, 0.06712482, 0.00087538, 0.00011556]
  T_cam_imu:
  - [0.01779318, 0.99967549, -0.01822936, 0.07008565]
  - [-0.9998017, 0.01795239, 0.00860714, -0.01771023]
  - [0.00893160, 0.01807260, 0.99979678, 0.00399246]
  - [0.0, 0.0, 0.0, 1.0]
  timeshift_cam_imu: -8.121e-05
  rostopic: /cam0/image_raw
  resolution: [752, 480]
cam1:
  camera_model: pinhole
  intrinsics: [400.0, 400.0, 376.0, 240.0]
  distortion_model: equidistant
  distortion_coeffs: [0.1, 0.01, -0.001, 0.0001]
  rostopic: /cam1/image_raw
  resolution: [752, 480]
  cam_overlaps: [0]
)";

const char* kImu = R"(#Accelerometers
accelerometer_noise_density: 1.86e-03   #Noise density (continuous-time)
accelerometer_random_walk:   4.33e-04   #Bias random walk
#Gyroscopes
gyroscope_noise_density:     1.87e-04   #Noise density (continuous-time)
gyroscope_random_walk:       2.66e-05   #Bias random walk
rostopic:                    /imu0      #the IMU ROS topic
update_rate:                 200.0      #Hz (for discretization of the values above)
)";

const char* kTarget = R"(target_type: 'checkerboard'
targetCols: 6
targetRows: 7
rowSpacingMeters: 0.06
colSpacingMeters: 0.06
)";

TEST(Camchain, ReadsKalibrExample) {
  const std::string dir = testing::TempDir("cfg");
  auto chain = LoadCameraChain(Write(dir, "camchain.yaml", kCamchain));
  ASSERT_TRUE(chain.ok()) << chain.status().message();
  ASSERT_EQ(chain->cameras.size(), 2u);
  const CameraConfig& c = chain->cameras[0];
  EXPECT_EQ(c.rostopic, "/cam0/image_raw");
  EXPECT_DOUBLE_EQ(c.intrinsics.fu, 461.629);
  EXPECT_DOUBLE_EQ(c.intrinsics.cv, 246.049);
  EXPECT_EQ(c.intrinsics.distortion, DistortionModel::kRadTan);
  EXPECT_DOUBLE_EQ(c.intrinsics.coeffs[3], 0.00011556);
  EXPECT_EQ(c.intrinsics.width, 752);
  ASSERT_TRUE(c.T_C_I.has_value());
  EXPECT_NEAR(c.T_C_I->t.x(), 0.07008565, 1e-12);
  // The matrix is re-orthonormalised; its rows were given to 8 digits.
  EXPECT_NEAR(c.T_C_I->R()(0, 1), 0.99967549, 1e-6);
  EXPECT_DOUBLE_EQ(c.timeshift_cam_imu_s, -8.121e-05);
  EXPECT_EQ(chain->cameras[1].intrinsics.distortion, DistortionModel::kEquidistant);
  EXPECT_FALSE(chain->cameras[1].T_C_I.has_value());
}

struct BadCase {
  const char* from;
  const char* to;
  const char* message;
};

TEST(Camchain, BadValuesNameFileAndKey) {
  const std::string dir = testing::TempDir("cfg");
  const BadCase cases[] = {
      {"  intrinsics: [461.629, 460.152, 362.680, 246.049]", "  intrinsics: [461.629, 460.152, 362.680]",
       "key 'cam0.intrinsics' (line 3): should be [fu, fv, pu, pv], but got 3 values"},
      {"  camera_model: pinhole\n  intrinsics: [461", "  camera_model: omni\n  intrinsics: [461",
       "camera model 'omni' is not supported"},
      {"  rostopic: /cam0/image_raw\n", "", "missing key 'cam0.rostopic'"},
      {"  resolution: [752, 480]\ncam1", "  resolution: [752, -480]\ncam1",
       "key 'cam0.resolution'"},
      {"  distortion_model: radtan", "  distortion_model: fov", "distortion model 'fov'"},
      {"  - [0.0, 0.0, 0.0, 1.0]", "  - [0.0, 0.0, 1.0, 1.0]", "last row of a rigid transform"},
      {"  - [-0.9998017, 0.01795239", "  - [-0.5, 0.01795239", "not a rotation"},
      {"461.629, 460.152", "abc, 460.152", "element 0 should be a finite number, but is 'abc'"},
      // The outside probe: coefficients without a model were dropped.
      {"  distortion_model: radtan\n", "", "given without 'distortion_model'"},
      {"  distortion_model: radtan", "  distortion_model: none", "with distortion_model 'none'"},
      // Duplicate keys: yaml-cpp answers with the first, the second was ignored.
      {"  rostopic: /cam0/image_raw\n", "  rostopic: /cam0/image_raw\n  rostopic: /cam0/other\n",
       "key 'rostopic' (line 13) appears twice"},
  };
  for (const auto& c : cases) {
    std::string text = kCamchain;
    const size_t at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, std::strlen(c.from), c.to);
    const std::string path = Write(dir, "bad.yaml", text);
    auto chain = LoadCameraChain(path);
    ASSERT_FALSE(chain.ok()) << c.to;
    EXPECT_NE(chain.status().message().find(c.message), std::string::npos)
        << "got: " << chain.status().message();
    EXPECT_EQ(chain.status().message().rfind(path, 0), 0u) << chain.status().message();
  }
  auto none = LoadCameraChain(Write(dir, "empty.yaml", "foo: 1\n"));
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("missing key 'cam0'"), std::string::npos);
  auto syntax = LoadCameraChain(Write(dir, "syntax.yaml", "cam0: [1, 2\n"));
  ASSERT_FALSE(syntax.ok());
  EXPECT_NE(syntax.status().message().find("YAML syntax error at line"), std::string::npos);
  auto missing = LoadCameraChain(dir + "/nope.yaml");
  EXPECT_NE(missing.status().message().find("no such file"), std::string::npos);
}

TEST(ImuConfig, ReadsKalibrFormatTopLevelAndUnderImu0) {
  const std::string dir = testing::TempDir("cfg");
  auto imu = LoadImuConfig(Write(dir, "imu.yaml", kImu));
  ASSERT_TRUE(imu.ok()) << imu.status().message();
  EXPECT_EQ(imu->rostopic, "/imu0");
  EXPECT_DOUBLE_EQ(imu->update_rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(imu->accelerometer_noise_density, 1.86e-03);
  EXPECT_DOUBLE_EQ(imu->gyroscope_random_walk, 2.66e-05);
  std::string nested = "imu0:\n";
  std::istringstream lines(kImu);
  for (std::string l; std::getline(lines, l);) nested += "  " + l + "\n";
  auto imu0 = LoadImuConfig(Write(dir, "imu0.yaml", nested));
  ASSERT_TRUE(imu0.ok()) << imu0.status().message();
  EXPECT_DOUBLE_EQ(imu0->gyroscope_noise_density, 1.87e-04);
}

TEST(ImuConfig, NegativeOrMissingNoiseIsRefused) {
  const std::string dir = testing::TempDir("cfg");
  std::string text = kImu;
  text.replace(text.find("1.87e-04"), 8, "-1.87e-4");
  auto neg = LoadImuConfig(Write(dir, "neg.yaml", text));
  ASSERT_FALSE(neg.ok());
  EXPECT_NE(neg.status().message().find("key 'gyroscope_noise_density' (line 5): should be positive"),
            std::string::npos)
      << neg.status().message();
  text = kImu;
  text.replace(text.find("update_rate:"), 12, "update_rat:");
  auto missing = LoadImuConfig(Write(dir, "missing.yaml", text));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("missing key 'update_rate'"), std::string::npos);
}

TEST(TargetConfig, CheckerboardAndRefusals) {
  const std::string dir = testing::TempDir("cfg");
  auto t = LoadTargetConfig(Write(dir, "target.yaml", kTarget));
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->cols, 6);
  EXPECT_EQ(t->rows, 7);
  EXPECT_EQ(t->NumCorners(), 42);
  EXPECT_EQ(t->CornerInBoard(7), Eigen::Vector3d(0.06, 0.06, 0.0));
  auto april = LoadTargetConfig(Write(dir, "april.yaml",
                                      "target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 6\n"
                                      "tagSize: 0.088\ntagSpacing: 0.3\n"));
  ASSERT_TRUE(april.ok()) << april.status().message();
  EXPECT_EQ(april->NumCorners(), 144);
  auto circles = LoadTargetConfig(Write(dir, "circles.yaml", "target_type: circlegrid\n"));
  ASSERT_FALSE(circles.ok());
  EXPECT_NE(circles.status().message().find("'circlegrid' is not supported"), std::string::npos);
  auto april_bad = LoadTargetConfig(Write(dir, "april2.yaml", "target_type: aprilgrid\ntagCols: 6\n"));
  EXPECT_NE(april_bad.status().message().find("missing key 'tagRows'"), std::string::npos);
  std::string zero = kTarget;
  zero.replace(zero.find("targetCols: 6"), 13, "targetCols: 0");
  auto z = LoadTargetConfig(Write(dir, "zero.yaml", zero));
  ASSERT_FALSE(z.ok());
  EXPECT_NE(z.status().message().find("key 'targetCols'"), std::string::npos);
  std::string neg = kTarget;
  neg.replace(neg.find("rowSpacingMeters: 0.06"), 22, "rowSpacingMeters: 0");
  EXPECT_NE(LoadTargetConfig(Write(dir, "neg.yaml", neg)).status().message().find("should be positive"),
            std::string::npos);
}

const char* kRig = R"(camchain: camchain.yaml
imu: /abs/imu.yaml
lidar:
  topic: /os_cloud_node/points
  time_field: {name: t, unit: ns, base: relative}
  min_range_m: 1.0
  max_range_m: 80
gravity_m_s2: 9.8066
priors:
  T_I_L:
    rpy_deg: [0, 0, 90]
    xyz_m: [0.1, 0.0, -0.05]
    sigma_rpy_deg: [5, 5, 5]
    sigma_xyz_m: [0.1, 0.1, 0.1]
solver:
  max_iterations: 30
  linear_solver: sparse_schur
)";

TEST(RigConfig, ReadsEveryKey) {
  const std::string dir = testing::TempDir("cfg");
  auto rig = LoadRigConfig(Write(dir, "rig.yaml", kRig));
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  EXPECT_EQ(rig->camchain_path, dir + "/camchain.yaml");
  EXPECT_EQ(rig->imu_path, "/abs/imu.yaml");
  EXPECT_EQ(rig->lidar_topic, "/os_cloud_node/points");
  EXPECT_EQ(rig->lidar_time.name, "t");
  EXPECT_EQ(rig->lidar_time.unit, TimeUnit::kNanoseconds);
  EXPECT_DOUBLE_EQ(rig->lidar_max_range_m, 80.0);
  EXPECT_DOUBLE_EQ(rig->gravity_m_s2, 9.8066);
  ASSERT_TRUE(rig->prior_T_I_L.has_value());
  EXPECT_FALSE(rig->prior_T_I_C.has_value());
  EXPECT_LT((rig->prior_T_I_L->T_I_X.R() * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-12);
  EXPECT_NEAR(rig->prior_T_I_L->sigma(0), 5 * M_PI / 180, 1e-15);
  EXPECT_EQ(rig->solver.linear_solver, "sparse_schur");
  EXPECT_EQ(rig->solver.max_iterations, 30);
}

TEST(RigConfig, TyposAndImpossibleValuesAreErrors) {
  const std::string dir = testing::TempDir("cfg");
  const BadCase cases[] = {
      {"  topic: /os", "  topik: /os", "unknown key 'lidar.topik'"},
      {"gravity_m_s2: 9.8066", "gravity_m_s2: 1.0", "within 9.7 .. 9.9"},
      {"unit: ns", "unit: minutes", "key 'lidar.time_field.unit'"},
      {"max_range_m: 80", "max_range_m: 0.5", "min_range_m < max_range_m"},
      {"sigma_xyz_m: [0.1, 0.1, 0.1]", "sigma_xyz_m: [0.1, 0, 0.1]", "sigmas should be positive"},
      {"linear_solver: sparse_schur", "linear_solver: dense_qr", "sparse_normal_cholesky or sparse_schur"},
      {"lidar:\n  topic: /os_cloud_node/points\n", "lidar:\n", "missing key 'lidar.topic'"},
  };
  for (const auto& c : cases) {
    std::string text = kRig;
    const size_t at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, std::strlen(c.from), c.to);
    auto rig = LoadRigConfig(Write(dir, "bad_rig.yaml", text));
    ASSERT_FALSE(rig.ok()) << c.to;
    EXPECT_NE(rig.status().message().find(c.message), std::string::npos)
        << "got: " << rig.status().message();
  }
}

}  // namespace
}  // namespace lvicalib

namespace lvicalib {
namespace {

TEST(YamlFiles, OversizedDeeplyNestedAndAliasBombFilesAreRefusedQuickly) {
  // The outside probe's YAML cases: a 50 MB file took 19 s and 3.7 GB; a
  // 10,000-level nesting and a billion-laughs alias bomb must not crash or
  // expand. Each is an error naming the file.
  const std::string dir = testing::TempDir("yaml_bombs");
  {
    std::ofstream big(dir + "/big.yaml");
    big << "rostopic: /imu\ncomment: \"" << std::string(5 << 20, 'x') << "\"\n";
  }
  {
    std::ofstream nested(dir + "/nested.yaml");
    nested << "rostopic: /imu\nnest: " << std::string(10000, '[') << std::string(10000, ']') << "\n";
  }
  {
    std::ofstream bomb(dir + "/bomb.yaml");
    bomb << "rostopic: /imu\na0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
    for (int i = 1; i < 12; ++i) {
      bomb << "a" << i << ": &a" << i << " [";
      for (int k = 0; k < 10; ++k) bomb << (k ? ", " : "") << "*a" << i - 1;
      bomb << "]\n";
    }
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"big.yaml", "far larger than any configuration file"},
      {"nested.yaml", "YAML syntax error at line 2"},
      {"bomb.yaml", "YAML values once aliases are expanded"},
  };
  for (const auto& [name, expected] : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    auto imu = LoadImuConfig(dir + "/" + name);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_FALSE(imu.ok()) << name;
    EXPECT_NE(imu.status().message().find(dir + "/" + name), std::string::npos) << imu.status().message();
    EXPECT_NE(imu.status().message().find(expected), std::string::npos) << imu.status().message();
    EXPECT_LT(s, 5.0) << name;
  }
}

TEST(YamlFiles, AliasesAreCheckedOnceWhereTheirAnchorIsDefined) {
  const std::string dir = testing::TempDir("yaml_aliases");
  // Anchors shared between cameras load: the intrinsics are read through the
  // alias as if written out.
  std::string shared = kCamchain;
  shared.replace(shared.find("intrinsics: ["), 13, "intrinsics: &k [");
  shared += "cam2:\n  camera_model: pinhole\n  intrinsics: *k\n  distortion_model: radtan\n"
            "  distortion_coeffs: [0, 0, 0, 0]\n  resolution: [752, 480]\n  rostopic: /cam2/image_raw\n";
  auto chain = LoadCameraChain(Write(dir, "shared.yaml", shared));
  ASSERT_TRUE(chain.ok()) << chain.status().message();
  ASSERT_EQ(chain->cameras.size(), 3u);
  EXPECT_EQ(chain->cameras[2].intrinsics.fu, 461.629);
  EXPECT_EQ(chain->cameras[2].intrinsics.cv, chain->cameras[0].intrinsics.cv);

  const std::vector<std::pair<std::string, std::string>> cases = {
      // The fuzzer's slow unit (tests/data/fuzz_regressions/camchain_yaml_fuzzer/):
      // a list that holds itself took 13.6 s and 1.27 GB under ASan when the
      // old check walked it up to its node cap.
      {"rostopic: /imu\nloop: &a0 [x, , o, *a0]\n",
       "alias '*a0' (line 2) is inside the value its anchor '&a0' names"},
      {"rostopic: /imu\nm: &m {k: *m}\n", "alias '*m' (line 2) is inside the value"},
      // An alias used as a key repeats the key it aliases.
      {"&t rostopic: /imu\n*t : /other\n", "key 'rostopic' (line 2) appears twice"},
      // A duplicate inside an anchored map is found where the map is written,
      // once, not at each alias.
      {"rostopic: /imu\nm: &m {a: 1, a: 2}\nn: *m\n", "key 'a' (line 2) appears twice"},
      // Aliases of aliases count as the values they stand for: 10 x 10^4
      // values is past the cap although the file has 50 of them.
      {"rostopic: /imu\na0: &a0 [x, x, x, x, x, x, x, x, x, x]\n"
       "a1: &a1 [*a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0]\n"
       "a2: &a2 [*a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1]\n"
       "a3: &a3 [*a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2]\n"
       "a4: [*a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3]\n",
       "more than 100000 YAML values once aliases are expanded"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string path = Write(dir, "bad.yaml", text);
    auto imu = LoadImuConfig(path);
    ASSERT_FALSE(imu.ok()) << text;
    EXPECT_EQ(imu.status().message().rfind(path + ": ", 0), 0u) << imu.status().message();
    EXPECT_NE(imu.status().message().find(expected), std::string::npos) << imu.status().message();
  }
}

TEST(RigConfig, ARigWithoutALidarSectionLoads) {
  // A camera-IMU rig (the outside probe: this was a CHECK failure).
  const std::string dir = testing::TempDir("rig_nolidar");
  std::ofstream(dir + "/rig.yaml") << "gravity_m_s2: 9.81\n";
  auto rig = LoadRigConfig(dir + "/rig.yaml");
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  EXPECT_TRUE(rig->lidar_topic.empty());
}

TEST(TargetConfig, AnAbsurdlyLargeBoardIsRefused) {
  const std::string dir = testing::TempDir("target_big");
  std::ofstream(dir + "/t.yaml") << "target_type: checkerboard\ntargetCols: 2000000000\ntargetRows: 3\n"
                                    "rowSpacingMeters: 0.05\ncolSpacingMeters: 0.05\n";
  auto t = LoadTargetConfig(dir + "/t.yaml");
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("targetCols"), std::string::npos) << t.status().message();
  EXPECT_NE(t.status().message().find("at most 1000 a side"), std::string::npos) << t.status().message();
}

TEST(RigConfig, TheShippedExampleLoads) {
  auto rig = LoadRigConfig(std::string(LVICALIB_SOURCE_DIR) + "/configs/rig.example.yaml");
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  EXPECT_TRUE(rig->lidar_time.IsAuto());
  EXPECT_TRUE(rig->prior_T_I_L.has_value());
  ASSERT_TRUE(rig->board_extent_m.has_value());
  EXPECT_DOUBLE_EQ((*rig->board_extent_m)[1], 0.94);
}

// gt_trajectory.csv: read, interpolated between samples, and every malformed
// line refused with the file and the line.
TEST(TruthTrajectory, ReadsInterpolatesAndRefusesWithFileAndLine) {
  const std::string dir = testing::TempDir("truth_traj");
  const std::string header = "# a comment\nt_ns,px,py,pz,qx,qy,qz,qw,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz\n";
  // A rotation of 0.2 rad about z over 10 ms, moving along x at 1 m/s.
  const double s = std::sin(0.1), c = std::cos(0.1);
  const std::string good = header + "1000,0,0,0,0,0,0,1,1,0,0,0.01,0,0,0,0,0.1\n" +
                           "10001000,0.01,0,0,0,0," + std::to_string(s) + "," + std::to_string(c) +
                           ",1,0,0,0.03,0,0,0,0,0.3\n";
  auto t = LoadTruthTrajectory(Write(dir, "good.csv", good));
  ASSERT_TRUE(t.ok()) << t.status().message();
  ASSERT_EQ(t->states.size(), 2u);
  TruthTrajectory::State x;
  ASSERT_TRUE(t->At(5001000, &x));
  EXPECT_NEAR(x.T_W_I.t.x(), 0.005, 1e-12);
  EXPECT_NEAR(AngleBetween(x.T_W_I.q, Quat(Eigen::AngleAxisd(0.1, Vec3::UnitZ()))), 0.0, 1e-6);
  EXPECT_NEAR(x.b_g.x(), 0.02, 1e-12);
  EXPECT_NEAR(x.b_a.z(), 0.2, 1e-12);
  ASSERT_TRUE(t->At(1000, &x));
  EXPECT_EQ(x.T_W_I.t.x(), 0.0);
  EXPECT_FALSE(t->At(999, &x));
  EXPECT_FALSE(t->At(10001001, &x));

  const std::string row = "2000,0,0,0,0,0,0,1,0,0,0,0,0,0,0,0,0\n";
  const struct {
    std::string text, message;
  } bad[] = {
      {"t,px\n" + row, "bad.csv line 1: header should be 't_ns,px,py,pz,qx,qy,qz,qw,vx,vy,vz,"},
      {header + row + "1000,0,0,0,0,0,0,1,0,0,0,0,0,0,0,0,0\n", "bad.csv line 4: stamp 1000 does not follow 2000"},
      {header + "2000,0,0,0,0,0,0,1,0,0,0,0,0,0,0,0\n", "bad.csv line 3: expected t_ns and 16 finite numbers"},
      {header + "2000,0,0,nan,0,0,0,1,0,0,0,0,0,0,0,0,0\n", "bad.csv line 3: expected t_ns and 16 finite numbers"},
      {header + "x,0,0,0,0,0,0,1,0,0,0,0,0,0,0,0,0\n", "bad.csv line 3: expected t_ns (an integer)"},
      {header + "2000,0,0,0,0,0,0,2,0,0,0,0,0,0,0,0,0\n", "bad.csv line 3: q_W_I is not a unit quaternion"},
      {header + row, "bad.csv: fewer than 2 states"},
      {"", "bad.csv: empty file"},
  };
  for (const auto& b : bad) {
    auto r = LoadTruthTrajectory(Write(dir, "bad.csv", b.text));
    ASSERT_FALSE(r.ok()) << b.message;
    EXPECT_NE(r.status().message().find(b.message), std::string::npos) << r.status().message();
  }
  EXPECT_FALSE(LoadTruthTrajectory(dir).ok());  // a folder
}

}  // namespace
}  // namespace lvicalib
