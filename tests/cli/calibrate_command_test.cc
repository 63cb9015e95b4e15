// End-to-end: simulate the short suite, calibrate it from no guess through
// the real detector, LiDAR odometry, board planes and the EKF, compare with
// the truth; and the degenerate recordings a user can hand the tool.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "cli/cli_runner.h"
#include "io/test_bags.h"
#include "lvicalib/config/camchain.h"
#include "lvicalib/config/ground_truth.h"

namespace lvicalib {
namespace {

using testing::CliRun;
using testing::RunCli;

const std::string kShort = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/short_test.yaml";

std::string Simulate(const std::string& dir, const std::string& scenario, const std::string& extra = "") {
  CliRun s = RunCli("simulate --scenario " + scenario + " --out " + dir + " --quiet " + extra);
  EXPECT_EQ(s.exit_code, 0) << s.output;
  return "--bag " + dir + "/data.bag --cam " + dir + "/camchain.yaml --imu " + dir + "/imu.yaml --target " + dir +
         "/target.yaml --rig " + dir + "/rig.yaml --cache-dir none --quiet";
}

// A copy of short_test.yaml with `key: value` lines replaced.
std::string Variant(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& lines) {
  std::ifstream in(kShort);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  for (const auto& [from, to] : lines) {
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  std::system(("mkdir -p " + dir).c_str());
  const std::string path = dir + "/scenario.yaml";
  std::ofstream(path) << text;
  return path;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Pose PoseOf(const YAML::Node& m) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) M(r, c) = m[r][c].as<double>();
  }
  return Pose::FromMatrix(M);
}

Vec6 Vec6Of(const YAML::Node& v) {
  Vec6 out;
  for (int i = 0; i < 6; ++i) out(i) = v[i].as<double>();
  return out;
}

// Every DoF of the truth inside 3 sigma: delta = Minus(truth, estimate) in
// the tangent of the estimate (rad, m) against sigma (deg, m).
void ExpectTruthInside3Sigma(const YAML::Node& sol, const char* name, const Pose& truth) {
  const Pose est = PoseOf(sol[std::string("T_") + name]);
  Vec6 sigma = Vec6Of(sol[std::string("sigma_") + name]);
  sigma.head<3>() *= M_PI / 180.0;
  const Vec6 d = Minus(truth, est);
  for (int i = 0; i < 6; ++i) {
    EXPECT_LE(std::abs(d(i)), 3.0 * sigma(i)) << name << " DoF " << i << ": error " << d(i) << ", sigma " << sigma(i);
  }
}

// `args` (from Simulate) with the rig YAML replaced by a copy named `name`
// that ends with an estimation: block.
std::string WithEstimation(const std::string& dir, const std::string& args, const std::string& name,
                           const std::string& block) {
  std::ifstream in(dir + "/sim/rig.yaml");
  std::stringstream rig;
  rig << in.rdbuf();
  std::ofstream(dir + "/sim/" + name) << rig.str() << "estimation:\n" << block;
  const std::string rig_path = dir + "/sim/rig.yaml";
  std::string a = args;
  a.replace(a.find(rig_path), rig_path.size(), dir + "/sim/" + name);
  return a;
}

TEST(CalibrateCommand, JointAndIndividualModesOnTheShortSuite) {
  const std::string dir = testing::TempDir("calibrate");
  const std::string args = Simulate(dir + "/sim", kShort);
  CliRun c = RunCli("calibrate " + args + " --out " + dir + "/out --compare-individual --ground-truth " + dir +
                    "/sim/gt.yaml");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  for (const char* row : {"camera-IMU filtered", "camera-IMU smoothed", "LiDAR-IMU filtered", "LiDAR-IMU smoothed",
                          "chained filtered", "chained smoothed", "joint filtered", "joint smoothed"}) {
    EXPECT_NE(c.output.find(row), std::string::npos) << row << "\n" << c.output;
  }
  auto gt = LoadGroundTruth(dir + "/sim/gt.yaml");
  ASSERT_TRUE(gt.ok());
  const YAML::Node y = YAML::LoadFile(dir + "/out/results.yaml");
  const YAML::Node f = y["filtered"];
  ASSERT_TRUE(f["T_C_L"]) << "no T_C_L in results.yaml";
  const PoseError e_C = ErrorOf(PoseOf(f["T_I_C"]), gt->T_I_C);
  const PoseError e_L = ErrorOf(PoseOf(f["T_I_L"]), gt->T_I_L);
  const PoseError e_CL = ErrorOf(PoseOf(f["T_C_L"]), gt->T_C_L);
  const PoseError e_chain = ErrorOf(PoseOf(y["individual"]["chained"]["T_C_L"]), gt->T_C_L);
  std::printf("joint filtered, short suite: T_I_C %.4f deg %.2f mm, T_I_L %.4f deg %.2f mm, T_C_L %.4f deg %.2f mm; "
              "individual chained T_C_L %.4f deg %.2f mm\n",
              e_C.rotation_deg, 1e3 * e_C.translation_m, e_L.rotation_deg, 1e3 * e_L.translation_m,
              e_CL.rotation_deg, 1e3 * e_CL.translation_m, e_chain.rotation_deg, 1e3 * e_chain.translation_m);
  EXPECT_LT(e_C.rotation_deg, 0.05);
  EXPECT_LT(e_C.translation_m, 3e-3);
  EXPECT_LT(e_L.rotation_deg, 0.05);
  EXPECT_LT(e_L.translation_m, 4e-3);
  // The paper's claim: the joint T_C_L beats the chain of the individual ones.
  EXPECT_LT(e_CL.translation_m, e_chain.translation_m);
  for (const auto& [name, truth] : {std::pair<const char*, Pose>{"I_C", gt->T_I_C}, {"I_L", gt->T_I_L}}) {
    ExpectTruthInside3Sigma(f, name, truth);
  }
  ExpectTruthInside3Sigma(y["individual"]["camera_imu"], "I_C", gt->T_I_C);
  ExpectTruthInside3Sigma(y["individual"]["lidar_imu"], "I_L", gt->T_I_L);
  // The smoothed solution: bounds, at least as accurate as the filtered one
  // (within 0.002 degree and 0.3 mm: on 12 s both are at their noise level,
  // 1-sigma about 0.01 degree and 1 mm), the truth inside 3 sigma of the
  // Ceres covariance.
  const YAML::Node sm = y["smoothed"];
  ASSERT_TRUE(sm["T_I_L"]) << "no smoothed solution";
  EXPECT_TRUE(sm["covariance_ok"].as<bool>());
  const PoseError s_C = ErrorOf(PoseOf(sm["T_I_C"]), gt->T_I_C);
  const PoseError s_L = ErrorOf(PoseOf(sm["T_I_L"]), gt->T_I_L);
  std::printf("joint smoothed, short suite: T_I_C %.4f deg %.2f mm, T_I_L %.4f deg %.2f mm\n", s_C.rotation_deg,
              1e3 * s_C.translation_m, s_L.rotation_deg, 1e3 * s_L.translation_m);
  EXPECT_LT(s_C.rotation_deg, 0.05);
  EXPECT_LT(s_C.translation_m, 3e-3);
  EXPECT_LT(s_L.rotation_deg, 0.05);
  EXPECT_LT(s_L.translation_m, 4e-3);
  EXPECT_LE(s_C.rotation_deg, e_C.rotation_deg + 0.002);
  EXPECT_LE(s_C.translation_m, e_C.translation_m + 3e-4);
  EXPECT_LE(s_L.rotation_deg, e_L.rotation_deg + 0.002);
  EXPECT_LE(s_L.translation_m, e_L.translation_m + 3e-4);
  for (const auto& [name, truth] : {std::pair<const char*, Pose>{"I_C", gt->T_I_C}, {"I_L", gt->T_I_L}}) {
    ExpectTruthInside3Sigma(sm, name, truth);
  }
  ASSERT_TRUE(sm["covariance_I_L_I_C"]);
  ASSERT_TRUE(sm["residual_rms"]);
  EXPECT_LT(sm["residual_rms"]["pixels"].as<double>(), 0.5);
  EXPECT_GE(sm["outer_iterations"].size(), 2u);
  ExpectTruthInside3Sigma(y["individual"]["camera_imu_smoothed"], "I_C", gt->T_I_C);
  ExpectTruthInside3Sigma(y["individual"]["lidar_imu_smoothed"], "I_L", gt->T_I_L);

  // The 12x12 covariance is symmetric positive definite.
  Eigen::Matrix<double, 12, 12> P;
  for (int r = 0; r < 12; ++r) {
    for (int k = 0; k < 12; ++k) P(r, k) = f["covariance_I_C_I_L"][r][k].as<double>();
  }
  EXPECT_LT((P - P.transpose()).norm(), 1e-12 * P.norm());
  const Eigen::LLT<Eigen::Matrix<double, 12, 12>> llt(P);
  EXPECT_EQ(llt.info(), Eigen::Success);
  // The history: one row per update period, 3-sigma shrinking from the prior.
  std::ifstream h(dir + "/out/filter_history.csv");
  std::string line, first, last;
  int rows = 0;
  while (std::getline(h, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("t_s", 0) == 0) continue;
    if (rows++ == 0) first = line;
    last = line;
  }
  EXPECT_GT(rows, 50);
  auto column = [](const std::string& row, int i) {
    std::stringstream ss(row);
    std::string v;
    for (int k = 0; k <= i; ++k) std::getline(ss, v, ',');
    return std::stod(v);
  };
  EXPECT_LT(column(last, 2 + 2 * 9), 0.5 * column(first, 2 + 2 * 9));  // I_L x 3-sigma
  EXPECT_EQ(c.output.find("nan"), std::string::npos);
  // Every estimation setting echoed, in the rig YAML's form.
  ASSERT_TRUE(y["estimation"]) << "no estimation block in results.yaml";
  EXPECT_EQ(y["estimation"]["filter"]["gate_probability"].as<double>(), 0.999);
  EXPECT_EQ(y["estimation"]["matcher"]["min_inliers"].as<int>(), 30);
  EXPECT_EQ(y["estimation"]["batch"]["scan_pose_reference"].as<std::string>(), "first");

  // The files other tools read carry the smoothed solution, with the bag's
  // frame ids (calibration_exports_test reads them as those tools do).
  const auto exported_T_I_C = [](const std::string& out) -> std::optional<Pose> {
    auto chain = LoadCameraChain(out + "/camchain-imucam.yaml");
    if (!chain.ok() || !chain->cameras[0].T_C_I) return std::nullopt;
    return chain->cameras[0].T_C_I->Inverse();
  };
  const auto exported = exported_T_I_C(dir + "/out");
  ASSERT_TRUE(exported.has_value());
  EXPECT_LT(ErrorOf(*exported, PoseOf(sm["T_I_C"])).rotation_deg, 1e-7);  // results.yaml has 12 digits
  EXPECT_LT(ErrorOf(*exported, PoseOf(sm["T_I_C"])).translation_m, 1e-9);
  EXPECT_NEAR(YAML::LoadFile(dir + "/out/camchain-imucam.yaml")["cam0"]["timeshift_cam_imu"].as<double>(),
              sm["dt_I_C_s"].as<double>(), 1e-12);
  const YAML::Node tf = YAML::LoadFile(dir + "/out/tf_static.yaml")["transforms"];
  ASSERT_EQ(tf.size(), 2u);
  EXPECT_EQ(tf[0]["header"]["frame_id"].as<std::string>(), "imu");
  EXPECT_EQ(tf[0]["child_frame_id"].as<std::string>(), "os_lidar");
  EXPECT_EQ(tf[1]["child_frame_id"].as<std::string>(), "camera");
  EXPECT_NEAR(tf[0]["transform"]["translation"]["z"].as<double>(), PoseOf(sm["T_I_L"]).t.z(), 1e-9);
  for (const char* name : {"lidar-imu.yaml", "static_transforms.launch", "extrinsics.urdf"}) {
    EXPECT_TRUE(std::ifstream(dir + "/out/" + name).good()) << name;
  }
  EXPECT_NE(c.output.find("lvicalib.log, camchain-imucam.yaml, lidar-imu.yaml, tf_static.yaml"), std::string::npos) << c.output;

  // The terminal: no glog prefixes (the INFO lines are in the run's log,
  // with them); --verbose prints the INFO lines too.
  const std::regex glog_prefix("(^|\n)[IWEF][0-9]{8} [0-9:.]+ +[0-9]+ [a-z_]+\\.cc:[0-9]+\\]");
  EXPECT_FALSE(std::regex_search(c.output, glog_prefix)) << c.output;
  const std::string log = ReadFile(dir + "/out/lvicalib.log");
  EXPECT_TRUE(std::regex_search(log, glog_prefix)) << log;
  EXPECT_NE(log.find("batch (joint) outer 1"), std::string::npos) << log;

  // The report: report.html opens in chromium from disk, report.pdf has
  // the pages written, and every figure's number matches results.yaml
  // (tests/data/check_report.py; the short suite's range noise is 1 cm).
  std::smatch pages;
  ASSERT_TRUE(std::regex_search(c.output, pages, std::regex("report\\.pdf \\(([0-9]+) pages\\)"))) << c.output;
  const std::string check = std::string(LVICALIB_DEBIAN_PYTHON) + " " + LVICALIB_TEST_DATA_DIR + "/check_report.py " +
                            dir + "/out " + pages[1].str() + " 0.01";
  const CliRun checked = testing::RunShell(check);
  EXPECT_EQ(checked.exit_code, 0) << check << "\n" << checked.output;
  std::printf("%s", checked.output.c_str());
  // `lvicalib report` redraws the same page from the folder alone.
  const std::string first_html = ReadFile(dir + "/out/report.html");
  CliRun redraw = RunCli("report " + dir + "/out");
  ASSERT_EQ(redraw.exit_code, 0) << redraw.output;
  EXPECT_EQ(ReadFile(dir + "/out/report.html"), first_html);
  EXPECT_NE(redraw.output.find("report.pdf (" + pages[1].str() + " pages"), std::string::npos) << redraw.output;

  // --no-batch: the filtered solution only.
  CliRun nb = RunCli("calibrate " + args + " --out " + dir + "/out_nb --mode camera-imu --no-batch");
  ASSERT_EQ(nb.exit_code, 0) << nb.output;

  const YAML::Node ynb = YAML::LoadFile(dir + "/out_nb/results.yaml");
  EXPECT_TRUE(ynb["filtered"]["T_I_C"]);
  EXPECT_FALSE(ynb["smoothed"]);
  const auto exported_nb = exported_T_I_C(dir + "/out_nb");
  ASSERT_TRUE(exported_nb.has_value());
  EXPECT_LT(ErrorOf(*exported_nb, PoseOf(ynb["filtered"]["T_I_C"])).translation_m, 1e-9);
  EXPECT_FALSE(std::ifstream(dir + "/out_nb/lidar-imu.yaml").good()) << "a camera-imu run wrote lidar-imu.yaml";
  // Its report has the answer and the convergence, and says why it has no
  // residuals and no overlays.
  const std::string nb_html = ReadFile(dir + "/out_nb/report.html");
  EXPECT_NE(nb_html.find("id=\"convergence-I_C\""), std::string::npos);
  EXPECT_EQ(nb_html.find("id=\"convergence-I_L\""), std::string::npos);
  EXPECT_NE(nb_html.find("This run has no batch residuals"), std::string::npos);
  EXPECT_NE(nb_html.find("This run has no overlays"), std::string::npos);

  // The LiDAR-IMU mode alone needs neither camera files nor the board.
  CliRun l = RunCli("calibrate --bag " + dir + "/sim/data.bag --imu " + dir + "/sim/imu.yaml --rig " + dir +
                    "/sim/rig.yaml --mode lidar-imu --quiet --verbose --no-report --out " + dir + "/out_l");
  ASSERT_EQ(l.exit_code, 0) << l.output;
  for (const char* name : {"report.html", "report.pdf", "report_data/report_data.yaml"}) {
    EXPECT_FALSE(std::ifstream(dir + "/out_l/" + name).good()) << name << " written with --no-report";
  }
  // `lvicalib report` on a folder without report_data/ draws what
  // results.yaml holds; on one without results.yaml it names the file.
  CliRun lr = RunCli("report " + dir + "/out_l");
  EXPECT_EQ(lr.exit_code, 0) << lr.output;
  CliRun none = RunCli("report " + dir + "/sim");
  EXPECT_EQ(none.exit_code, 1) << none.output;
  EXPECT_NE(none.output.find(dir + "/sim/results.yaml: cannot be opened"), std::string::npos) << none.output;
  {
    // Every INFO line of the log is on the terminal too.
    std::istringstream lines(ReadFile(dir + "/out_l/lvicalib.log"));
    int info = 0;
    for (std::string line; std::getline(lines, line);) {
      if (line.empty() || line[0] != 'I' || line.find("] ") == std::string::npos) continue;
      ++info;
      EXPECT_NE(l.output.find(line.substr(line.find("] ") + 2)), std::string::npos) << line;
    }
    EXPECT_GT(info, 0);
  }
  const YAML::Node yl = YAML::LoadFile(dir + "/out_l/results.yaml");
  EXPECT_LT(ErrorOf(PoseOf(yl["filtered"]["T_I_L"]), gt->T_I_L).translation_m, 6e-3);
  EXPECT_FALSE(yl["filtered"]["T_I_C"]);
  EXPECT_TRUE(std::ifstream(dir + "/out_l/lidar-imu.yaml").good());
  EXPECT_FALSE(std::ifstream(dir + "/out_l/camchain-imucam.yaml").good()) << "a lidar-imu run wrote a camchain";
}

TEST(CalibrateCommand, DegenerateAndBadInputsSayWhatIsMissing) {
  const std::string dir = testing::TempDir("calibrate_bad");
  const std::string args = Simulate(dir + "/sim", kShort);
  // Missing topics and arguments.
  CliRun t = RunCli("calibrate " + args + " --out " + dir + "/o1 --lidar-topic /nope");
  EXPECT_EQ(t.exit_code, 1);
  EXPECT_NE(t.output.find("/nope"), std::string::npos) << t.output;
  CliRun m = RunCli("calibrate " + args + " --out " + dir + "/o1 --mode both");
  EXPECT_EQ(m.exit_code, 1);
  EXPECT_NE(m.output.find("joint, camera-imu or lidar-imu"), std::string::npos) << m.output;
  CliRun missing = RunCli("calibrate --bag x.bag");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("are required"), std::string::npos);
  {
    // The outside probe: a prior 100 degrees off with a tight sigma ended
    // 110 degrees off with exit 0. The data's hand-eye rotation refutes it.
    auto gt = LoadGroundTruth(dir + "/sim/gt.yaml");
    ASSERT_TRUE(gt.ok());
    const Pose wrong = Plus(gt->T_I_L, (Vec6() << 100.0 * M_PI / 180.0, 0, 0, 0, 0, 0).finished());
    const Vec3 rpy = RpyFromRotation(wrong.R()) * 180.0 / M_PI;
    std::ifstream in(dir + "/sim/rig.yaml");
    std::stringstream rig;
    rig << in.rdbuf();
    char prior[300];
    std::snprintf(prior, sizeof(prior), "priors:\n  T_I_L: {rpy_deg: [%.6f, %.6f, %.6f], xyz_m: [0, 0, 0], "
                  "sigma_rpy_deg: [1, 1, 1], sigma_xyz_m: [0.1, 0.1, 0.1]}\n", rpy.x(), rpy.y(), rpy.z());
    std::ofstream(dir + "/sim/rig_wrong_prior.yaml") << rig.str() << prior;
    std::string wrong_args = args;
    wrong_args.replace(wrong_args.find(dir + "/sim/rig.yaml"), (dir + "/sim/rig.yaml").size(),
                       dir + "/sim/rig_wrong_prior.yaml");
    CliRun p = RunCli("calibrate " + wrong_args + " --out " + dir + "/o_prior");
    EXPECT_EQ(p.exit_code, 1) << p.output;
    const size_t at = p.output.find("the rig YAML's prior R_I_L is ");
    ASSERT_NE(at, std::string::npos) << p.output;
    EXPECT_NEAR(std::atof(p.output.c_str() + at + 30), 100.0, 1.0) << p.output;  // the hand-eye's own error
    EXPECT_NE(p.output.find("from the hand-eye rotation of the data"), std::string::npos) << p.output;
  }

  // The rig YAML's estimation: block reaches the run, a flag given on the
  // command line wins over it, and a wrong key is refused before any work.
  {
    auto with_rig = [&](const std::string& name, const std::string& block) {
      return WithEstimation(dir, args, name, block);
    };
    const std::string strict =
        with_rig("rig_strict.yaml", "  calibrate:\n    min_accepted_frames: 100000\n    camera_rate_hz: 2\n");
    CliRun e = RunCli("calibrate " + strict + " --out " + dir + "/o_est --camera-rate 5");
    EXPECT_EQ(e.exit_code, 1) << e.output;
    const size_t at = e.output.find(" frames show the board");
    ASSERT_NE(at, std::string::npos) << e.output;
    // "only N of M frames ...": M from the flag's 5 Hz over the 12 s suite,
    // not the YAML's 2 Hz.
    const size_t of = e.output.rfind(" of ", at);
    ASSERT_NE(of, std::string::npos) << e.output;
    EXPECT_GT(std::atoi(e.output.c_str() + of + 4), 40) << e.output;
    std::ifstream none(dir + "/o_est/results.yaml");
    EXPECT_FALSE(none.good());
    CliRun k = RunCli("calibrate " + with_rig("rig_typo.yaml", "  filter:\n    gate_probabilty: 0.99\n") + " --out " +
                      dir + "/o_typo");
    EXPECT_EQ(k.exit_code, 1) << k.output;
    EXPECT_NE(k.output.find("rig_typo.yaml: key 'estimation.filter.gate_probabilty'"), std::string::npos) << k.output;
    EXPECT_NE(k.output.find("unknown estimation setting"), std::string::npos) << k.output;
    EXPECT_EQ(k.output.find("corner noise"), std::string::npos) << "refused before any work: " << k.output;
  }

  // A blank board (its squares the colour of the background): no
  // detections; the LiDAR alone still calibrates.
  const std::string noboard = Simulate(
      dir + "/noboard", Variant(dir + "/noboard_cfg", {{"gray_levels: [25, 230, 110]", "gray_levels: [110, 110, 110]"}}));
  CliRun nb = RunCli("calibrate " + noboard + " --out " + dir + "/o2");
  EXPECT_EQ(nb.exit_code, 1);
  EXPECT_NE(nb.output.find("the camera cannot be calibrated"), std::string::npos) << nb.output;
  EXPECT_NE(nb.output.find("--mode lidar-imu"), std::string::npos) << nb.output;
  std::ifstream none(dir + "/o2/results.yaml");
  EXPECT_FALSE(none.good()) << "a failed run must not write results";
  CliRun nbl = RunCli("calibrate " + noboard + " --out " + dir + "/o3 --mode lidar-imu");
  EXPECT_EQ(nbl.exit_code, 0) << nbl.output;

  // Static only: the still start and nothing else.
  const std::string still = Simulate(dir + "/still", kShort, "--duration 1.8");
  CliRun st = RunCli("calibrate " + still + " --out " + dir + "/o4");
  EXPECT_EQ(st.exit_code, 1);
  EXPECT_NE(st.output.find("never moves"), std::string::npos) << st.output;

  // Yaw only (the low-excitation motion on the short suite's sensors).
  const std::string yaw = Simulate(
      dir + "/yaw", Variant(dir + "/yaw_cfg", {{"translation_amplitude_m: [0.25, 0.25, 0.15]", "translation_amplitude_m: [0, 0, 0]"},
                                               {"rotation_amplitude_deg: [18, 15, 20]", "rotation_amplitude_deg: [0, 0, 20]"}}));
  CliRun y = RunCli("calibrate " + yaw + " --out " + dir + "/o5");
  EXPECT_EQ(y.exit_code, 1);
  EXPECT_NE(y.output.find("fewer than two axes"), std::string::npos) << y.output;
  EXPECT_EQ(y.output.find("nan"), std::string::npos);
}

// The joint smoothed errors of the run in out_dir against the truth in
// sim_dir, printed under `label` and held to the bounds (degrees, metres).
struct Bounds {
  double rot_L_deg, trans_L_m, rot_C_deg, trans_C_m;
};
void ExpectSmoothedWithin(const std::string& sim_dir, const std::string& out_dir, const std::string& label,
                          const Bounds& b) {
  auto gt = LoadGroundTruth(sim_dir + "/gt.yaml");
  ASSERT_TRUE(gt.ok());
  const YAML::Node y = YAML::LoadFile(out_dir + "/results.yaml");
  const PoseError e_L = ErrorOf(PoseOf(y["smoothed"]["T_I_L"]), gt->T_I_L);
  const PoseError e_C = ErrorOf(PoseOf(y["smoothed"]["T_I_C"]), gt->T_I_C);
  std::printf("%s, joint smoothed: T_I_L %.4f deg %.2f mm, T_I_C %.4f deg %.2f mm\n", label.c_str(),
              e_L.rotation_deg, 1e3 * e_L.translation_m, e_C.rotation_deg, 1e3 * e_C.translation_m);
  EXPECT_LT(e_L.rotation_deg, b.rot_L_deg) << label;
  EXPECT_LT(e_L.translation_m, b.trans_L_m) << label;
  EXPECT_LT(e_C.rotation_deg, b.rot_C_deg) << label;
  EXPECT_LT(e_C.translation_m, b.trans_C_m) << label;
}

TEST(CalibrateCommand, SparseVelodyneLayoutAndCompressedImages) {
  // The VLP-16 variant (16 rings, unorganized Velodyne cloud with `time`,
  // 640x480 PNG CompressedImage): every sweep must match (the 1 m cells of
  // MatcherOptionsFor), and the joint solution hold its bounds.
  const std::string dir = testing::TempDir("calibrate_vlp");
  const std::string args =
      Simulate(dir + "/sim", std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/vlp16.yaml", "--duration 20");
  CliRun c = RunCli("calibrate " + args + " --out " + dir + "/out --outer-iterations 2");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(c.output.find("199 of 199 sweeps matched"), std::string::npos) << c.output;
  ExpectSmoothedWithin(dir + "/sim", dir + "/out", "VLP-16 variant, 20 s", {0.15, 5e-3, 0.05, 3e-3});
  // The re-matching against the trajectory's map (the default in the joint
  // mode, BatchOptions::rematch_map) against the odometry's: the odometry's
  // map drifts, and its error, which noise draws share, shows in T_I_L's
  // rotation (4 draws of 30 s at 2 cm: roll -0.066 against -0.016 degree).
  const std::string odometry_args =
      WithEstimation(dir, args, "rig_odometry.yaml", "  batch:\n    rematch_map: odometry\n");
  CliRun o = RunCli("calibrate " + odometry_args + " --out " + dir + "/out_odometry --outer-iterations 2");
  ASSERT_EQ(o.exit_code == 0 || o.exit_code == 3, true) << o.output;
  auto gt = LoadGroundTruth(dir + "/sim/gt.yaml");
  ASSERT_TRUE(gt.ok());
  const PoseError e_map = ErrorOf(PoseOf(YAML::LoadFile(dir + "/out/results.yaml")["smoothed"]["T_I_L"]), gt->T_I_L);
  const PoseError e_odo =
      ErrorOf(PoseOf(YAML::LoadFile(dir + "/out_odometry/results.yaml")["smoothed"]["T_I_L"]), gt->T_I_L);
  std::printf("VLP-16 variant, joint smoothed T_I_L: %.4f deg with the trajectory's map, %.4f with the odometry's\n",
              e_map.rotation_deg, e_odo.rotation_deg);
  EXPECT_LT(e_map.rotation_deg, 0.6 * e_odo.rotation_deg);
}

TEST(CalibrateCommand, KalibrAprilGridEndToEnd) {
  // Kalibr's AprilGrid (6x6 tag36h11, configs/sim/short_aprilgrid.yaml),
  // with the rig YAML's board_extent_m taken out: the camera-LiDAR planes
  // then use the grid's own area. The bounds are the checkerboard's on the
  // same suite (JointAndIndividualModesOnTheShortSuite).
  const std::string dir = testing::TempDir("calibrate_aprilgrid");
  const std::string args =
      Simulate(dir + "/sim", std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/short_aprilgrid.yaml");
  {
    std::ifstream in(dir + "/sim/rig.yaml");
    std::stringstream kept;
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("board_extent_m", 0) != 0) kept << line << "\n";
    }
    std::ofstream(dir + "/sim/rig.yaml") << kept.str();
  }
  CliRun c = RunCli("calibrate " + args + " --out " + dir + "/out --ground-truth " + dir + "/sim/gt.yaml --no-report");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(c.output.find("the AprilGrid's own area"), std::string::npos) << c.output;
  ExpectSmoothedWithin(dir + "/sim", dir + "/out", "AprilGrid, short suite", {0.05, 4e-3, 0.05, 3e-3});
  const YAML::Node y = YAML::LoadFile(dir + "/out/results.yaml");
  EXPECT_GT(y["filtered"]["updates"]["planes"].as<int>(), 20) << "the plane family should be on";
}

TEST(CalibrateCommand, EvenCheckerboardEndToEnd) {
  // A 10x8 board (cols + rows even: it looks the same turned by 180
  // degrees), once refused: its frames' order is resolved across frames
  // against the IMU's turn, and the run holds the short suite's bounds.
  const std::string dir = testing::TempDir("calibrate_even");
  const std::string args = Simulate(dir + "/sim", Variant(dir + "/cfg", {{"  cols: 11 ", "  cols: 10 "}}));
  CliRun c = RunCli("calibrate " + args + " --out " + dir + "/out --no-report --outer-iterations 1");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(c.output.find("board order (cols + rows even): "), std::string::npos) << c.output;
  EXPECT_NE(c.output.find(", 0 refused as too close to call"), std::string::npos) << c.output;
  ExpectSmoothedWithin(dir + "/sim", dir + "/out", "10x8 board, short suite", {0.05, 4e-3, 0.05, 3e-3});
}

TEST(CalibrateCommand, LowExcitationFlagsTheWeakDirections) {
  // Yaw only, no translation: hand-eye cannot give the rotations, so the rig
  // YAML carries rough priors (2 degrees and 5 cm off the truth, sigma 3
  // degrees and 10 cm); the covariance must name what the data leave open.
  const std::string dir = testing::TempDir("calibrate_low");
  const std::string args = Simulate(
      dir + "/sim", Variant(dir + "/cfg", {{"translation_amplitude_m: [0.25, 0.25, 0.15]", "translation_amplitude_m: [0, 0, 0]"},
                                           {"rotation_amplitude_deg: [18, 15, 20]", "rotation_amplitude_deg: [0, 0, 20]"}}));
  auto gt = LoadGroundTruth(dir + "/sim/gt.yaml");
  ASSERT_TRUE(gt.ok());
  auto prior = [](const char* name, const Pose& T) {
    const Pose off = Plus(T, (Vec6() << 0.02, -0.02, 0.02, 0.05, -0.03, 0.04).finished());
    const Vec3 rpy = RpyFromRotation(off.R()) * 180.0 / M_PI;
    char buf[300];
    std::snprintf(buf, sizeof(buf), "  %s: {rpy_deg: [%.6f, %.6f, %.6f], xyz_m: [%.6f, %.6f, %.6f], "
                  "sigma_rpy_deg: [3, 3, 3], sigma_xyz_m: [0.1, 0.1, 0.1]}\n", name, rpy.x(), rpy.y(), rpy.z(),
                  off.t.x(), off.t.y(), off.t.z());
    return std::string(buf);
  };
  std::ofstream(dir + "/sim/rig.yaml", std::ios::app) << "priors:\n" << prior("T_I_L", gt->T_I_L) << prior("T_I_C", gt->T_I_C);
  CliRun c = RunCli("calibrate " + args + " --out " + dir + "/out");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(c.output.find("prior instead"), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("weakly observed"), std::string::npos) << c.output;
  const YAML::Node y = YAML::LoadFile(dir + "/out/results.yaml");
  const YAML::Node weak = y["smoothed"]["weak_directions"];
  ASSERT_TRUE(weak.IsSequence());
  EXPECT_GE(weak.size(), 1u);
  std::string all;
  for (const auto& w : weak) all += w.as<std::string>() + "\n";
  std::printf("low excitation, weak directions:\n%s", all.c_str());
  // Yaw only: the translations along the yaw axis cannot be seen.
  EXPECT_NE(all.find("translation"), std::string::npos) << all;
  EXPECT_EQ(c.output.find("nan"), std::string::npos);
}

// Clock offsets (issue: unsynchronised sensors). A camera 25 ms late and a
// LiDAR 8 ms early (t_I = t_S + dt_I_S: -25 ms and +8 ms), no guess: the rate
// correlation finds them, the EKF and the batch refine them, and the
// extrinsics keep the bounds of the synchronous run.
double ExpectOffsets(const YAML::Node& sol, const char* what, double dt_C, double dt_L, double bound_C,
                     double bound_L) {
  const double e_C = sol["dt_I_C_s"].as<double>() - dt_C, e_L = sol["dt_I_L_s"].as<double>() - dt_L;
  const double s_C = sol["sigma_dt_I_C_s"].as<double>(), s_L = sol["sigma_dt_I_L_s"].as<double>();
  std::printf("%s: dt_I_C error %.4f ms (1-sigma %.4f), dt_I_L error %.4f ms (1-sigma %.4f)\n", what, 1e3 * e_C,
              1e3 * s_C, 1e3 * e_L, 1e3 * s_L);
  EXPECT_LT(std::abs(e_C), bound_C) << what;
  EXPECT_LT(std::abs(e_L), bound_L) << what;
  EXPECT_LE(std::abs(e_C), 3 * s_C) << what;
  EXPECT_LE(std::abs(e_L), 3 * s_L) << what;
  EXPECT_GT(s_C, 0.0);
  EXPECT_GT(s_L, 0.0);
  return e_C;
}

// "" when a and b are the same text with the same numbers to `rel`
// (relative), else the first difference.
std::string DifferenceBeyond(const std::string& a, const std::string& b, double rel) {
  static const std::regex number(R"([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)");
  auto split = [](const std::string& s, std::vector<double>* values) {
    std::string text;
    size_t last = 0;
    for (auto it = std::sregex_iterator(s.begin(), s.end(), number); it != std::sregex_iterator(); ++it) {
      text += s.substr(last, it->position() - last) + "#";
      values->push_back(std::stod(it->str()));
      last = it->position() + it->length();
    }
    return text + s.substr(last);
  };
  std::vector<double> va, vb;
  if (split(a, &va) != split(b, &vb)) return "the text differs, not only its numbers";
  for (size_t i = 0; i < va.size(); ++i) {
    if (std::abs(va[i] - vb[i]) > rel * std::max({std::abs(va[i]), std::abs(vb[i]), 1e-300})) {
      return "number " + std::to_string(i) + ": " + std::to_string(va[i]) + " against " + std::to_string(vb[i]);
    }
  }
  return "";
}

TEST(CalibrateCommand, ResultsDoNotDependOnTheThreadCount) {
  // results.yaml holds no timings (they go to timings.yaml), and nothing in
  // the pipeline depends on thread scheduling or on memory addresses: the
  // same inputs on the same thread count give the same bytes, and on 1, 2
  // and 4 threads the same numbers to 1e-9 (Ceres sums a cost over its
  // threads' shares, so a final cost's last digits follow the count), with
  // the LiDAR sweeps held in memory or read from the bag at every pass.
  const std::string dir = testing::TempDir("calibrate_determinism");
  const std::string args = Simulate(dir + "/sim", kShort);
  std::string first;
  std::map<std::string, std::string> by_count;
  for (const char* threads : {"1", "4", "2", "2"}) {
    const std::string out = dir + "/out_" + threads;
    CliRun c = RunCli("calibrate " + args + " --threads " + threads + " --out " + out + " --force");
    ASSERT_EQ(c.exit_code, 0) << c.output;
    const std::string yaml = ReadFile(out + "/results.yaml");
    ASSERT_FALSE(yaml.empty());
    EXPECT_EQ(yaml.find("wall_s"), std::string::npos) << "timings belong in timings.yaml";
    if (by_count.count(threads)) {
      EXPECT_TRUE(yaml == by_count[threads]) << "two runs on " << threads << " threads differ";
    }
    by_count[threads] = yaml;
    if (first.empty()) {
      first = yaml;
    } else {
      EXPECT_EQ(DifferenceBeyond(yaml, first, 1e-9), "") << "results.yaml with --threads " << threads
                                                          << " differs from --threads 1";
    }
    const std::string timings = ReadFile(out + "/timings.yaml");
    EXPECT_NE(timings.find("wall_s: "), std::string::npos);
    for (const char* stage : {"imu_read: ", "camera: ", "lidar_read: ", "lidar_init: ", "filter_joint: ",
                              "batch_joint: ", "rematch_s: ["}) {
      EXPECT_NE(timings.find(stage), std::string::npos) << stage << " missing from timings.yaml:\n" << timings;
    }
  }
  // The sweeps decoded once, on a second reader while the camera runs, and
  // held in memory (the default), or read from the bag at every pass after
  // the camera: the same bytes.
  {
    CliRun c = RunCli("calibrate " + args + " --threads 2 --sweep-store-gb 0 --background-lidar-read=false --out " +
                      dir + "/no_store --force");
    ASSERT_EQ(c.exit_code, 0) << c.output;
    // An INFO line: in the run's log, not on the terminal (no --verbose).
    EXPECT_NE(ReadFile(dir + "/no_store/lvicalib.log").find("read from the recording at every pass"),
              std::string::npos);
    EXPECT_EQ(c.output.find("read from the recording at every pass"), std::string::npos) << c.output;
    EXPECT_TRUE(ReadFile(dir + "/no_store/results.yaml") == by_count["2"])
        << "results.yaml without the sweep store differs";
  }
  // The same recording as a ROS 2 bag (rosbag2, sqlite3 storage, CDR
  // messages) and as MCAP: the same bytes.
  {
    CliRun s = RunCli("simulate --scenario " + kShort + " --out " + dir + "/sim_mcap --quiet --format mcap");
    ASSERT_EQ(s.exit_code, 0) << s.output;
    std::string mcap_args = args;
    mcap_args.replace(mcap_args.find(dir + "/sim/data.bag"), (dir + "/sim/data.bag").size(),
                      dir + "/sim_mcap/data.mcap");
    CliRun c = RunCli("calibrate " + mcap_args + " --threads 2 --out " + dir + "/mcap --force");
    ASSERT_EQ(c.exit_code, 0) << c.output;
    EXPECT_TRUE(ReadFile(dir + "/mcap/results.yaml") == by_count["2"])
        << "results.yaml from the MCAP file differs from the ROS 1 bag's:\n"
        << DifferenceBeyond(ReadFile(dir + "/mcap/results.yaml"), by_count["2"], 0);
  }
  {
    CliRun s = RunCli("simulate --scenario " + kShort + " --out " + dir + "/sim_ros2 --quiet --format sqlite3");
    ASSERT_EQ(s.exit_code, 0) << s.output;
    EXPECT_NE(s.output.find(dir + "/sim_ros2/data (sqlite3)"), std::string::npos) << s.output;
    std::string ros2_args = args;
    ros2_args.replace(ros2_args.find(dir + "/sim/data.bag"), (dir + "/sim/data.bag").size(), dir + "/sim_ros2/data");
    CliRun c = RunCli("calibrate " + ros2_args + " --threads 2 --out " + dir + "/ros2 --force");
    ASSERT_EQ(c.exit_code, 0) << c.output;
    EXPECT_TRUE(ReadFile(dir + "/ros2/results.yaml") == by_count["2"])
        << "results.yaml from the ROS 2 bag differs from the ROS 1 bag's:\n"
        << DifferenceBeyond(ReadFile(dir + "/ros2/results.yaml"), by_count["2"], 0);
  }
  // The batch's covariance (Schur complement of the whole problem's
  // information) against ceres::Covariance with SuiteSparseQR.
  CliRun c = RunCli("calibrate " + args + " --check-covariance --out " + dir + "/check");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  const YAML::Node y = YAML::LoadFile(dir + "/check/results.yaml");
  ASSERT_TRUE(y["smoothed"]["covariance_check_vs_ceres"]) << c.output;
  const double diff = y["smoothed"]["covariance_check_vs_ceres"].as<double>();
  std::printf("covariance against ceres::Covariance: largest difference %.3g sigma_i sigma_j\n", diff);
  EXPECT_GE(diff, 0.0);
  EXPECT_LT(diff, 1e-6);
}

// The calibrate arguments of Simulate()'s recording with its bag replaced by
// one that `script` (tests/data) writes from it; "" when the script failed.
std::string WithEditedBag(const std::string& dir, const std::string& args, const std::string& script,
                          const std::string& script_args) {
  const std::string original = dir + "/sim/data.bag", edited = dir + "/edited.bag";
  const std::string cmd = std::string(LVICALIB_DEBIAN_PYTHON) + " " + LVICALIB_TEST_DATA_DIR + "/" + script + " " +
                          original + " " + edited + " " + script_args;
  if (std::system(cmd.c_str()) != 0) return "";
  std::string out = args;
  out.replace(out.find(original), original.size(), edited);
  return out;
}

// Every smoothed error against the truth below the bounds (deg, m).
void ExpectSmoothedErrorsBelow(const std::string& results, double deg, double m_I_C, double m_I_L) {
  const YAML::Node e = YAML::LoadFile(results)["smoothed"]["error_vs_truth"];
  ASSERT_TRUE(e) << results;
  std::printf("smoothed errors: T_I_C %.4f deg %.2f mm, T_I_L %.4f deg %.2f mm\n", e["I_C"][0].as<double>(),
              1e3 * e["I_C"][1].as<double>(), e["I_L"][0].as<double>(), 1e3 * e["I_L"][1].as<double>());
  EXPECT_LT(e["I_C"][0].as<double>(), deg);
  EXPECT_LT(e["I_C"][1].as<double>(), m_I_C);
  EXPECT_LT(e["I_L"][0].as<double>(), deg);
  EXPECT_LT(e["I_L"][1].as<double>(), m_I_L);
}

TEST(CalibrateCommand, NanAndInfInTheImuAndThePointsNeverReachTheResults) {
  // Every 50th IMU message gets a NaN or an Inf, every 97th point of every
  // sweep a NaN or an Inf x (tests/data/inject_nan.py, Debian's rosbag):
  // the readers drop and report them, and the calibration stays finite and
  // close to the truth.
  const std::string dir = testing::TempDir("calibrate_nan");
  const std::string args = Simulate(dir + "/sim", kShort);
  const std::string poisoned = WithEditedBag(dir, args, "inject_nan.py", "50 97");
  ASSERT_FALSE(poisoned.empty());
  CliRun c = RunCli("calibrate " + poisoned + " --out " + dir + "/out --ground-truth " + dir + "/sim/gt.yaml");
  ASSERT_TRUE(c.exit_code == 0 || c.exit_code == 3) << c.output;
  EXPECT_NE(c.output.find("has NaN/Inf values; message dropped"), std::string::npos) << c.output;
  for (const char* file : {"/out/results.yaml", "/out/filter_history.csv"}) {
    std::string text = ReadFile(dir + file);
    ASSERT_FALSE(text.empty()) << file;
    for (auto& ch : text) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    EXPECT_EQ(text.find("nan"), std::string::npos) << file;
    EXPECT_EQ(text.find("inf"), std::string::npos) << file;
  }
  ExpectSmoothedErrorsBelow(dir + "/out/results.yaml", 0.05, 3e-3, 4e-3);
}

TEST(CalibrateCommand, ImuGapsAreNamedAndTheLongestContinuousStretchIsUsed) {
  // The outside probe: a 0.5 s IMU gap during motion put the smoothed T_I_C
  // 4.7e8 m off with exit 0, and an IMU stamp of 0 was reported as
  // std::bad_alloc. Here both at once (tests/data/imu_gap.py): the stamp-0
  // sample is cut off by the gap after it, the 0.5 s gap at 8 s leaves the
  // first 8 s (with the still start) as the longest stretch.
  const std::string dir = testing::TempDir("calibrate_imu_gap");
  const std::string args = Simulate(dir + "/sim", kShort);
  const std::string gapped = WithEditedBag(dir, args, "imu_gap.py", "8.0 0.5");
  ASSERT_FALSE(gapped.empty());
  CliRun c = RunCli("calibrate " + gapped + " --out " + dir + "/out --ground-truth " + dir + "/sim/gt.yaml");
  EXPECT_NE(c.output.find("2 gap(s) longer than the limit in the IMU stream"), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("calibrating on the longest continuous stretch"), std::string::npos) << c.output;
  EXPECT_EQ(c.output.find("bad_alloc"), std::string::npos) << c.output;
  ASSERT_TRUE(c.exit_code == 0 || c.exit_code == 3) << c.output;
  ExpectSmoothedErrorsBelow(dir + "/out/results.yaml", 0.1, 5e-3, 5e-3);
}

TEST(CalibrateCommand, TheScanPoseStudyOptionsRunEndToEnd) {
  // --odometry_drift (the filter's drift state) and the batch's scan-pose
  // factors against the previous sweep: both calibrate the short suite, and
  // a wrong value is refused with the flag named.
  const std::string dir = testing::TempDir("calibrate_scan_options");
  const std::string args = Simulate(dir + "/sim", kShort);
  CliRun c = RunCli("calibrate " + args + " --out " + dir + "/out --ground-truth " + dir +
                    "/sim/gt.yaml --odometry_drift --batch-scan-pose-reference previous");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  auto gt = LoadGroundTruth(dir + "/sim/gt.yaml");
  ASSERT_TRUE(gt.ok());
  const YAML::Node y = YAML::LoadFile(dir + "/out/results.yaml");
  for (const char* key : {"filtered", "smoothed"}) {
    const PoseError e_L = ErrorOf(PoseOf(y[key]["T_I_L"]), gt->T_I_L);
    std::printf("%s T_I_L with the study options: %.4f deg, %.2f mm\n", key, e_L.rotation_deg, 1e3 * e_L.translation_m);
    EXPECT_LT(e_L.rotation_deg, 0.1) << key;
    EXPECT_LT(e_L.translation_m, 5e-3) << key;
    ExpectTruthInside3Sigma(y[key], "I_L", gt->T_I_L);
  }
  CliRun bad = RunCli("calibrate " + args + " --out " + dir + "/bad --batch-scan-pose-reference last");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("--batch-scan-pose-reference: 'last' is not first or previous"), std::string::npos)
      << bad.output;
}

TEST(CalibrateCommand, ClockOffsetsFoundWithoutAGuess) {
  const std::string dir = testing::TempDir("calibrate_offsets");
  const double dt_C = -0.025, dt_L = 0.008;
  const std::string args = Simulate(dir + "/sim", kShort, "--camera-offset -0.025 --lidar-offset 0.008");
  CliRun c = RunCli("calibrate " + args + " --out " + dir + "/out --ground-truth " + dir + "/sim/gt.yaml");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(c.output.find("camera clock offset by rate correlation"), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("clock offsets"), std::string::npos) << c.output;  // the table's rows
  auto gt = LoadGroundTruth(dir + "/sim/gt.yaml");
  ASSERT_TRUE(gt.ok());
  EXPECT_DOUBLE_EQ(gt->dt_I_C_s, dt_C);
  const YAML::Node y = YAML::LoadFile(dir + "/out/results.yaml");
  // 12 s of data: 1-sigma about 0.03 ms (camera) and 0.07 ms (LiDAR).
  ExpectOffsets(y["filtered"], "filtered", dt_C, dt_L, 1e-4, 3e-4);
  ExpectOffsets(y["smoothed"], "smoothed", dt_C, dt_L, 1e-4, 3e-4);
  for (const char* key : {"filtered", "smoothed"}) {
    const PoseError e_C = ErrorOf(PoseOf(y[key]["T_I_C"]), gt->T_I_C);
    const PoseError e_L = ErrorOf(PoseOf(y[key]["T_I_L"]), gt->T_I_L);
    EXPECT_LT(e_C.rotation_deg, 0.05) << key;
    EXPECT_LT(e_C.translation_m, 3e-3) << key;
    EXPECT_LT(e_L.rotation_deg, 0.05) << key;
    EXPECT_LT(e_L.translation_m, 4e-3) << key;
    ExpectTruthInside3Sigma(y[key], "I_C", gt->T_I_C);
    ExpectTruthInside3Sigma(y[key], "I_L", gt->T_I_L);
    // The 14x14 covariance carries the offsets.
    ASSERT_EQ(y[key]["covariance_with_offsets"].size(), 14u);
    EXPECT_GT(y[key]["covariance_with_offsets"][12][12].as<double>(), 0.0);
  }
  EXPECT_TRUE(y["smoothed"]["error_vs_truth"]["dt_I_C_s"]);

  // --fixed-time-offsets holds them at the prior: here none, so zero; the
  // recording is 25 ms off, so that run is written but suspect (exit 3).
  CliRun f = RunCli("calibrate " + args + " --out " + dir + "/fixed --no-batch --fixed-time-offsets");
  ASSERT_EQ(f.exit_code, 3) << f.output;
  const YAML::Node yf = YAML::LoadFile(dir + "/fixed/results.yaml");
  EXPECT_EQ(yf["filtered"]["dt_I_C_s"].as<double>(), 0.0);
  EXPECT_EQ(yf["filtered"]["dt_I_L_s"].as<double>(), 0.0);
  EXPECT_EQ(yf["filtered"]["sigma_dt_I_C_s"].as<double>(), 0.0);

  // A camchain with timeshift_cam_imu (Kalibr files only, camera-IMU mode):
  // it is the prior and, held fixed, exactly the result.
  {
    std::ifstream in(dir + "/sim/camchain.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::ofstream(dir + "/sim/camchain_shift.yaml") << ss.str() << "  timeshift_cam_imu: -0.025\n";
  }
  const std::string kalibr = "--bag " + dir + "/sim/data.bag --cam " + dir + "/sim/camchain_shift.yaml --imu " + dir +
                             "/sim/imu.yaml --target " + dir + "/sim/target.yaml --cache-dir none --quiet";
  CliRun p = RunCli("calibrate " + kalibr + " --mode camera-imu --out " + dir + "/prior --no-batch");
  ASSERT_EQ(p.exit_code, 0) << p.output;
  EXPECT_NE(p.output.find("timeshift_cam_imu -25.000 ms"), std::string::npos) << p.output;
  const YAML::Node yp = YAML::LoadFile(dir + "/prior/results.yaml");
  EXPECT_LT(std::abs(yp["filtered"]["dt_I_C_s"].as<double>() - dt_C), 1e-4);
  CliRun pf =
      RunCli("calibrate " + kalibr + " --mode camera-imu --out " + dir + "/prior_fixed --no-batch --fixed-time-offsets");
  ASSERT_EQ(pf.exit_code, 0) << pf.output;
  EXPECT_EQ(YAML::LoadFile(dir + "/prior_fixed/results.yaml")["filtered"]["dt_I_C_s"].as<double>(), -0.025);
}

TEST(CalibrateCommand, LargeClockOffsetsWithKalibrFilesOnly) {
  // A camera 90 ms late and a LiDAR stamped 60 ms late too (+-100 ms is the
  // issue's range), Kalibr files only in the camera-IMU mode (the run that
  // diverged before clock offsets were estimated), then joint.
  const std::string dir = testing::TempDir("calibrate_offsets_large");
  const std::string args = Simulate(dir + "/sim", kShort, "--camera-offset -0.09 --lidar-offset -0.06");
  const std::string kalibr = "--bag " + dir + "/sim/data.bag --cam " + dir + "/sim/camchain.yaml --imu " + dir +
                             "/sim/imu.yaml --target " + dir + "/sim/target.yaml --cache-dir none --quiet";
  CliRun k = RunCli("calibrate " + kalibr + " --mode camera-imu --out " + dir + "/cam");
  ASSERT_EQ(k.exit_code, 0) << k.output;
  const YAML::Node yk = YAML::LoadFile(dir + "/cam/results.yaml");
  EXPECT_LT(std::abs(yk["smoothed"]["dt_I_C_s"].as<double>() + 0.09), 1e-4);
  CliRun j = RunCli("calibrate " + args + " --out " + dir + "/joint --no-batch");
  ASSERT_EQ(j.exit_code, 0) << j.output;
  const YAML::Node yj = YAML::LoadFile(dir + "/joint/results.yaml");
  ExpectOffsets(yj["filtered"], "filtered, large offsets", -0.09, -0.06, 1e-4, 3e-4);
}

// Refusals name the stage and the real cause (issue: refusals that tell the
// truth), each on a recording that really has that cause.
TEST(CalibrateCommand, RefusalsNameTheRealCause) {
  const std::string dir = testing::TempDir("calibrate_causes");
  // The rig translates but never turns: hand-eye fails, and the gyro says why.
  const std::string still_rot = Simulate(
      dir + "/norot", Variant(dir + "/norot_cfg", {{"rotation_amplitude_deg: [18, 15, 20]", "rotation_amplitude_deg: [0, 0, 0]"}}));
  CliRun r = RunCli("calibrate " + still_rot + " --out " + dir + "/o1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("the gyro turned by at least 2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the rig barely rotates"), std::string::npos) << r.output;

  // The rig turns, but the LiDAR's range limits leave almost no points: the
  // odometry is named, with its counts and the refusals, and the motion is
  // not blamed.
  const std::string args = Simulate(dir + "/sim", kShort);
  {
    std::ifstream in(dir + "/sim/rig.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string rig = ss.str();
    const size_t at = rig.find("max_range_m: 100");
    ASSERT_NE(at, std::string::npos) << rig;
    rig.replace(at, std::string("max_range_m: 100").size(), "max_range_m: 0.8");
    std::ofstream(dir + "/sim/rig_short_range.yaml") << rig;
  }
  std::string short_range = args;
  short_range.replace(short_range.find(dir + "/sim/rig.yaml"), (dir + "/sim/rig.yaml").size(),
                      dir + "/sim/rig_short_range.yaml");
  CliRun o = RunCli("calibrate " + short_range + " --out " + dir + "/o2");
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_NE(o.output.find("LiDAR odometry (sweeps as recorded) matched 0 of"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("range limits"), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("barely rotates"), std::string::npos) << o.output;
  std::ifstream none(dir + "/o2/results.yaml");
  EXPECT_FALSE(none.good()) << "a refused run writes no results";
}

// A run whose data disagree with its noise model is written but marked
// suspect, with the figures, and exits 3: a camera 25 ms late with the
// offsets held at zero (the run that was confidently wrong before).
TEST(CalibrateCommand, ConfidentlyWrongRunsAreMarkedSuspect) {
  const std::string dir = testing::TempDir("calibrate_suspect");
  const std::string args = Simulate(dir + "/sim", kShort, "--camera-offset -0.025");
  CliRun c = RunCli("calibrate " + args + " --out " + dir + "/out --fixed-time-offsets");
  EXPECT_EQ(c.exit_code, 3) << c.output;
  EXPECT_NE(c.output.find("SUSPECT"), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("corner updates gated"), std::string::npos) << c.output;
  const YAML::Node y = YAML::LoadFile(dir + "/out/results.yaml");
  EXPECT_EQ(y["status"].as<std::string>(), "suspect");
  ASSERT_TRUE(y["quality_warnings"].IsSequence());
  EXPECT_GE(y["quality_warnings"].size(), 1u);
  EXPECT_GT(y["filtered"]["gated"]["corners"].as<int>(), 0);
  // The same recording with the offsets estimated is a plain success.
  CliRun ok = RunCli("calibrate " + args + " --out " + dir + "/ok --no-batch");
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_EQ(YAML::LoadFile(dir + "/ok/results.yaml")["status"].as<std::string>(), "ok");
}

// A board's stand in the LiDAR's plane fit biases every board plane the same
// way (random rig 2: a 0.54 x 0.36 m board on a 25 mm stand, 64-ring
// Velodyne at 1.6 cm). With the fit left on every inlier the planes share a
// bias and the run is suspect with the figures; with the fit on the board's
// outline (the default) that check passes.
TEST(CalibrateCommand, PlanesThatShareABiasAreMarkedSuspect) {
  const std::string dir = testing::TempDir("calibrate_plane_bias");
  const std::string args = Simulate(dir + "/sim", std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/paper_suite.yaml",
                                     "--random-rig 2 --duration 20");
  const std::string untrimmed =
      WithEstimation(dir, args, "rig_untrimmed.yaml", "  measurement:\n    board_plane_trim_to_outline: false\n");
  CliRun u = RunCli("calibrate " + untrimmed + " --out " + dir + "/untrimmed");
  EXPECT_EQ(u.exit_code, 3) << u.output;
  EXPECT_NE(u.output.find("plane residuals share a bias"), std::string::npos) << u.output;
  const YAML::Node yu = YAML::LoadFile(dir + "/untrimmed/results.yaml");
  EXPECT_EQ(yu["status"].as<std::string>(), "suspect");
  EXPECT_GT(yu["smoothed"]["whitened_residual_bias"]["planes"]["z"].as<double>(), 4.5);
  CliRun t = RunCli("calibrate " + args + " --out " + dir + "/trimmed");
  ASSERT_TRUE(t.exit_code == 0 || t.exit_code == 3) << t.output;
  EXPECT_EQ(t.output.find("share a bias"), std::string::npos) << t.output;
  const YAML::Node yt = YAML::LoadFile(dir + "/trimmed/results.yaml");
  EXPECT_LT(yt["smoothed"]["whitened_residual_bias"]["planes"]["z"].as<double>(), 3.0);
}

// A target file whose square size is 1 % larger than the printed board's
// (80.8 mm written for 80 mm): the camera's board poses are 1 % too far, the
// LiDAR's planes are not, and the extrinsics absorb what they can. The
// planes' distance residual then grows with the board's distance by about
// 10 mm per metre, and the run is suspect with the likely cause and its
// size; with the right size it is not. (Before this check, on this
// recording, only the filter-smoother comparison fired, at 3.1-3.9 sigmas,
// naming no cause; the smoothed NEES was 9104 of 14.)
TEST(CalibrateCommand, ABoardSizeErrorIsNamed) {
  const std::string dir = testing::TempDir("calibrate_board_size");
  const std::string args = Simulate(dir + "/sim", kShort);
  std::string target = ReadFile(dir + "/sim/target.yaml");
  for (const std::string key : {"rowSpacingMeters: ", "colSpacingMeters: "}) {
    const size_t at = target.find(key);
    ASSERT_NE(at, std::string::npos) << target;
    const size_t end = target.find('\n', at);
    const double spacing = std::stod(target.substr(at + key.size(), end - at - key.size()));
    EXPECT_DOUBLE_EQ(spacing, 0.08);
    target.replace(at, end - at, key + "0.0808");
  }
  std::ofstream(dir + "/sim/target_1pc.yaml") << target;
  std::string wrong = args;
  const std::string target_path = dir + "/sim/target.yaml";
  wrong.replace(wrong.find(target_path), target_path.size(), dir + "/sim/target_1pc.yaml");
  CliRun w = RunCli("calibrate " + wrong + " --out " + dir + "/wrong");
  EXPECT_EQ(w.exit_code, 3) << w.output;
  EXPECT_NE(w.output.find("in proportion to the board's distance"), std::string::npos) << w.output;
  EXPECT_NE(w.output.find("larger than the printed board's"), std::string::npos) << w.output;
  const YAML::Node yw = YAML::LoadFile(dir + "/wrong/results.yaml");
  const YAML::Node sw = yw["smoothed"]["plane_distance_slope"];
  ASSERT_TRUE(sw.IsMap());
  const double slope = sw["mm_per_m"].as<double>();
  std::printf("board 1 %% large: plane distance slope %.2f mm per m (z %.1f), over %d planes\n", slope,
              sw["z"].as<double>(), sw["planes"].as<int>());
  EXPECT_GT(sw["z"].as<double>(), 4.5);
  // 1 % of the camera's distance: 10 mm per metre, within 4 of its standard errors.
  EXPECT_NEAR(slope, 10.0, 4 * sw["standard_error_mm_per_m"].as<double>());
  CliRun ok = RunCli("calibrate " + args + " --out " + dir + "/ok");
  EXPECT_EQ(ok.output.find("in proportion to the board's distance"), std::string::npos) << ok.output;
  const YAML::Node so = YAML::LoadFile(dir + "/ok/results.yaml")["smoothed"]["plane_distance_slope"];
  ASSERT_TRUE(so.IsMap());
  std::printf("board right: plane distance slope %.2f mm per m (z %.1f)\n", so["mm_per_m"].as<double>(),
              so["z"].as<double>());
  EXPECT_LT(std::abs(so["z"].as<double>()), 4.5);
}

// Random rig 36 (64-ring Hesai at 4 cm, 20 Hz; a 7 x 4 board at 3.8 m),
// joint from no guess of T_I_L's translation: while the filter's prediction
// of the board's place is uncertain beyond the search's margin, the search
// can return another surface. Before the filter waited for the prediction, 31 of the 74 plane
// updates of these 12 s were gated and the run was suspect (on 30 s of the
// rig, the first searched sweep's plane pair was 279 mm off and accepted
// under a 0.37 m innovation sigma; the next 29 were gated). Now the early
// sweeps are not searched, and the run is ok.
TEST(CalibrateCommand, TheBoardIsSearchedOnlyOnceItsPlaceIsPredicted) {
  const std::string dir = testing::TempDir("calibrate_board_search");
  const std::string args = Simulate(dir + "/sim", std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/paper_suite.yaml",
                                     "--random-rig 36 --duration 12");
  CliRun r = RunCli("calibrate " + args + " --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node y = YAML::LoadFile(dir + "/out/results.yaml");
  EXPECT_EQ(y["status"].as<std::string>(), "ok");
  // "board planes (N sweeps not searched ...)": some, early.
  const size_t at = r.output.find(" sweeps not searched");
  ASSERT_NE(at, std::string::npos) << r.output;
  const size_t open = r.output.rfind('(', at);
  const int not_searched = std::stoi(r.output.substr(open + 1, at - open - 1));
  EXPECT_GT(not_searched, 0) << r.output;
  std::printf("random rig 36, 12 s: %d sweeps not searched for the board\n", not_searched);
}

// LiDARs at their datasheet noise (VLP-16: 3 cm): every sweep matches, the
// errors stay within the 1 cm bounds of JointAndIndividualModesOnTheShortSuite
// scaled by the noise ratio, and a run is either ok with the truth inside 3
// sigma or marked suspect, never confidently wrong.
TEST(CalibrateCommand, LidarAtThreeCentimetresOfRangeNoise) {
  const std::string dir = testing::TempDir("calibrate_noise");
  struct Case {
    const char* name;
    std::string scenario;
    std::string from, to, extra;
    double bound_deg, bound_m;
  };
  const std::string vlp = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/vlp16.yaml";
  for (const Case& c : {Case{"ouster32", kShort, "range_noise_m: 0.01 ", "range_noise_m: 0.03 ", "", 0.15, 0.012},
                        Case{"vlp16", vlp, "range_noise_m: 0.02 ", "range_noise_m: 0.03 ", "--duration 20", 0.15,
                             0.012}}) {
    std::ifstream in(c.scenario);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    const size_t at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    const std::string cfg = dir + "/" + c.name + ".yaml";
    std::ofstream(cfg) << text;
    const std::string args = Simulate(dir + "/" + c.name, cfg, c.extra);
    CliRun r = RunCli("calibrate " + args + " --out " + dir + "/" + c.name + "_out");
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.output;
    auto gt = LoadGroundTruth(dir + "/" + c.name + "/gt.yaml");
    ASSERT_TRUE(gt.ok());
    const YAML::Node y = YAML::LoadFile(dir + "/" + c.name + "_out/results.yaml");
    const std::string out = r.output;
    const size_t m = out.find(" sweeps matched");
    ASSERT_NE(m, std::string::npos) << out;
    // "N of M sweeps matched": at least 98 %.
    const size_t of = out.rfind(" of ", m);
    const size_t start = out.find_last_of(' ', of - 1) + 1;
    const int matched = std::stoi(out.substr(start, of - start)), total = std::stoi(out.substr(of + 4, m - of - 4));
    EXPECT_GE(100 * matched, 98 * total) << c.name << ": " << matched << " of " << total;
    const PoseError e_L = ErrorOf(PoseOf(y["smoothed"]["T_I_L"]), gt->T_I_L);
    const PoseError e_C = ErrorOf(PoseOf(y["smoothed"]["T_I_C"]), gt->T_I_C);
    std::printf("%s at 3 cm, joint smoothed: T_I_L %.4f deg %.2f mm, T_I_C %.4f deg %.2f mm, status %s\n", c.name,
                e_L.rotation_deg, 1e3 * e_L.translation_m, e_C.rotation_deg, 1e3 * e_C.translation_m,
                y["status"].as<std::string>().c_str());
    EXPECT_LT(e_L.rotation_deg, c.bound_deg) << c.name;
    EXPECT_LT(e_L.translation_m, c.bound_m) << c.name;
    EXPECT_LT(e_C.rotation_deg, 0.05) << c.name;
    EXPECT_LT(e_C.translation_m, 3e-3) << c.name;
    if (r.exit_code == 0) {
      ExpectTruthInside3Sigma(y["smoothed"], "I_L", gt->T_I_L);
      ExpectTruthInside3Sigma(y["smoothed"], "I_C", gt->T_I_C);
    } else {
      EXPECT_EQ(y["status"].as<std::string>(), "suspect");
      EXPECT_GE(y["quality_warnings"].size(), 1u);
    }
  }
}

}  // namespace
}  // namespace lvicalib
