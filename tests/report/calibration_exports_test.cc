// The files other tools read (report/calibration_exports.h): each read back
// the way its tool reads it, against the calibration it was written from.
#include "lvicalib/report/calibration_exports.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "io/test_bags.h"
#include "lvicalib/config/camchain.h"

namespace lvicalib {
namespace {

using testing::TempDir;

Pose TestPose(double rx, double ry, double rz, double tx, double ty, double tz) {
  return Pose(ExpQuat<double>(Vec3(rx, ry, rz)), Vec3(tx, ty, tz));
}

CameraConfig TestCamera() {
  CameraConfig c;
  c.name = "cam0";
  c.rostopic = "/camera/image_raw";
  c.intrinsics.fu = 1380.25;
  c.intrinsics.fv = 1379.0625;
  c.intrinsics.cu = 812.4375;
  c.intrinsics.cv = 601.3;
  c.intrinsics.width = 1600;
  c.intrinsics.height = 1200;
  c.intrinsics.distortion = DistortionModel::kRadTan;
  c.intrinsics.coeffs = {-0.2876, 0.0812, 1.3e-4, -2.1e-5};
  return c;
}

// A joint calibration as the pipeline reports it (the filtered solution:
// no batch ran), with the recording's frame ids.
CalibrationReport JointReport() {
  CalibrationReport r;
  r.mode = "joint";
  r.filtered.has_I_C = r.filtered.has_I_L = true;
  r.filtered.T_I_C = TestPose(1.9, -0.4, 0.7, 0.0412, -0.0735, 0.0218);
  r.filtered.T_I_L = TestPose(-0.3, 0.25, 2.6, -0.1134, 0.0561, 0.2047);
  r.filtered.dt_I_C_s = 0.0123456789;
  r.filtered.dt_I_L_s = -0.00187;
  r.camera = TestCamera();
  r.sensors = {"/imu/data", "/imu_link", "/camera/image_raw", "camera_optical", "/os_cloud_node/points", "os_lidar"};
  return r;
}

double RotationError(const Mat3& A, const Mat3& B) { return LogQuat<double>(Quat(A.transpose() * B)).norm(); }

TEST(CalibrationExports, CamchainReadBackAsACamPriorReproducesTheCalibration) {
  const CalibrationReport r = JointReport();
  const std::string dir = TempDir("roundtrip");
  auto written = WriteExportFiles(dir, r);
  ASSERT_TRUE(written.ok()) << written.status().message();
  EXPECT_EQ(*written, ExportFileNames());

  auto chain = LoadCameraChain(dir + "/camchain-imucam.yaml");
  ASSERT_TRUE(chain.ok()) << chain.status().message();
  ASSERT_EQ(chain->cameras.size(), 1u);
  const CameraConfig& c = chain->cameras[0];
  ASSERT_TRUE(c.T_C_I.has_value());
  const Pose T_I_C = c.T_C_I->Inverse();
  EXPECT_LT(RotationError(T_I_C.R(), r.filtered.T_I_C.R()), 1e-9);
  EXPECT_LT((T_I_C.t - r.filtered.T_I_C.t).norm(), 1e-9);
  EXPECT_TRUE(c.has_timeshift);
  EXPECT_EQ(c.timeshift_cam_imu_s, r.filtered.dt_I_C_s);  // %.17g reads back bit for bit
  const CameraConfig want = TestCamera();
  EXPECT_EQ(c.rostopic, want.rostopic);
  EXPECT_EQ(c.intrinsics.fu, want.intrinsics.fu);
  EXPECT_EQ(c.intrinsics.fv, want.intrinsics.fv);
  EXPECT_EQ(c.intrinsics.cu, want.intrinsics.cu);
  EXPECT_EQ(c.intrinsics.cv, want.intrinsics.cv);
  EXPECT_EQ(c.intrinsics.width, want.intrinsics.width);
  EXPECT_EQ(c.intrinsics.height, want.intrinsics.height);
  EXPECT_EQ(c.intrinsics.distortion, want.intrinsics.distortion);
  EXPECT_EQ(c.intrinsics.coeffs, want.intrinsics.coeffs);
}

// OpenVINS reads the camchain through cv::FileStorage, element by element
// (ov_core's YamlParser): the file must open in OpenCV, which needs the
// %YAML line and sequences indented under their key.
TEST(CalibrationExports, OpenCvFileStorageReadsTheCamchainAsOpenVinsDoes) {
  const CalibrationReport r = JointReport();
  const std::string dir = TempDir("opencv");
  ASSERT_TRUE(WriteExportFiles(dir, r).ok());
  for (const char* name : {"camchain-imucam.yaml", "lidar-imu.yaml"}) {
    cv::FileStorage fs;
    ASSERT_NO_THROW(fs.open(dir + "/" + name, cv::FileStorage::READ)) << name;
    ASSERT_TRUE(fs.isOpened()) << name;
  }
  cv::FileStorage fs(dir + "/camchain-imucam.yaml", cv::FileStorage::READ);
  const cv::FileNode cam = fs["cam0"];
  const Eigen::Matrix4d want = r.filtered.T_I_C.Inverse().Matrix();
  ASSERT_EQ(cam["T_cam_imu"].size(), 4u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(cam["T_cam_imu"][i].size(), 4u);
    for (int j = 0; j < 4; ++j) EXPECT_EQ(static_cast<double>(cam["T_cam_imu"][i][j]), want(i, j)) << i << j;
  }
  std::vector<double> intrinsics, coeffs;
  std::vector<int> resolution;
  std::string model;
  cam["intrinsics"] >> intrinsics;
  cam["distortion_coeffs"] >> coeffs;
  cam["resolution"] >> resolution;
  cam["distortion_model"] >> model;
  EXPECT_EQ(intrinsics, (std::vector<double>{1380.25, 1379.0625, 812.4375, 601.3}));
  EXPECT_EQ(coeffs, (std::vector<double>{-0.2876, 0.0812, 1.3e-4, -2.1e-5}));
  EXPECT_EQ(resolution, (std::vector<int>{1600, 1200}));
  EXPECT_EQ(model, "radtan");
  EXPECT_EQ(static_cast<double>(cam["timeshift_cam_imu"]), r.filtered.dt_I_C_s);

  cv::FileStorage lfs(dir + "/lidar-imu.yaml", cv::FileStorage::READ);
  const cv::FileNode lidar = lfs["lidar0"];
  const Eigen::Matrix4d want_L = r.filtered.T_I_L.Inverse().Matrix();
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) EXPECT_EQ(static_cast<double>(lidar["T_lidar_imu"][i][j]), want_L(i, j));
  }
  EXPECT_EQ(static_cast<double>(lidar["timeshift_lidar_imu"]), r.filtered.dt_I_L_s);
  EXPECT_EQ(static_cast<std::string>(lidar["rostopic"]), "/os_cloud_node/points");
}

// Runs tests/data/read_exports.py (PyYAML as Kalibr and rostopic read YAML,
// an XML parser for the launch file and the URDF) and returns its records
// by their first word.
std::multimap<std::string, std::vector<std::string>> PythonRead(const std::string& dir) {
  std::multimap<std::string, std::vector<std::string>> out;
  const std::string cmd = std::string(LVICALIB_DEBIAN_PYTHON) + " " + LVICALIB_TEST_DATA_DIR +
                          "/read_exports.py " + dir + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return out;
  std::string text;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof(buf), pipe)) text.append(buf, n);
  const int status = pclose(pipe);
  EXPECT_EQ(status, 0) << cmd << "\n" << text;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string s; words >> s;) w.push_back(s);
    if (!w.empty()) out.emplace(w[0], std::vector<std::string>(w.begin() + 1, w.end()));
  }
  return out;
}

double Num(const std::string& s) { return std::strtod(s.c_str(), nullptr); }

TEST(CalibrationExports, KalibrRosAndUrdfReadersGetTheCalibration) {
  ASSERT_STRNE(LVICALIB_DEBIAN_PYTHON, "") << "Debian's /usr/bin/python3 (python3-yaml, python3-numpy) is required";
  const CalibrationReport r = JointReport();
  const std::string dir = TempDir("python");
  ASSERT_TRUE(WriteExportFiles(dir, r).ok());
  const auto rec = PythonRead(dir);

  // The camchain and lidar-imu YAML as Kalibr loads them (yaml.safe_load,
  // the 4x4 as a numpy array): every value exactly.
  ASSERT_EQ(rec.count("camchain"), 1u);
  const auto& cam = rec.find("camchain")->second;
  ASSERT_EQ(cam.size(), 16u + 1 + 2 + 4 + 4 + 2 + 1);
  const Eigen::Matrix4d T_C_I = r.filtered.T_I_C.Inverse().Matrix();
  for (int k = 0; k < 16; ++k) EXPECT_EQ(Num(cam[k]), T_C_I(k / 4, k % 4)) << k;
  EXPECT_EQ(Num(cam[16]), r.filtered.dt_I_C_s);
  EXPECT_EQ(cam[17], "pinhole");
  EXPECT_EQ(cam[18], "radtan");
  EXPECT_EQ(Num(cam[19]), 1380.25);
  EXPECT_EQ(Num(cam[23]), -0.2876);
  EXPECT_EQ(cam[27], "1600");
  EXPECT_EQ(cam[29], "/camera/image_raw");
  ASSERT_EQ(rec.count("lidar"), 1u);
  const auto& lidar = rec.find("lidar")->second;
  ASSERT_EQ(lidar.size(), 18u);
  const Eigen::Matrix4d T_L_I = r.filtered.T_I_L.Inverse().Matrix();
  for (int k = 0; k < 16; ++k) EXPECT_EQ(Num(lidar[k]), T_L_I(k / 4, k % 4)) << k;
  EXPECT_EQ(Num(lidar[16]), r.filtered.dt_I_L_s);
  EXPECT_EQ(lidar[17], "/os_cloud_node/points");

  // tf, the launch file and the URDF: parent -> child is the child's pose in
  // the parent, with the bag's frame ids ("/imu_link" loses its '/').
  const std::map<std::string, Pose> want = {{"os_lidar", r.filtered.T_I_L}, {"camera_optical", r.filtered.T_I_C}};
  for (const char* kind : {"tf", "launch"}) {
    ASSERT_EQ(rec.count(kind), 2u) << kind;
    const double tol = std::string(kind) == "tf" ? 1e-15 : 1e-9;  // the launch arguments have 10 digits
    for (auto it = rec.lower_bound(kind); it != rec.upper_bound(kind); ++it) {
      const auto& w = it->second;
      ASSERT_EQ(w.size(), 9u);
      EXPECT_EQ(w[0], "imu_link");
      ASSERT_EQ(want.count(w[1]), 1u) << w[1];
      const Pose& T = want.at(w[1]);
      EXPECT_NEAR((Vec3(Num(w[2]), Num(w[3]), Num(w[4])) - T.t).norm(), 0.0, tol) << kind << " " << w[1];
      const Quat q(Num(w[8]), Num(w[5]), Num(w[6]), Num(w[7]));
      EXPECT_GE(q.w(), 0.0);
      EXPECT_LT(RotationError(q.normalized().toRotationMatrix(), T.R()), tol) << kind << " " << w[1];
    }
  }
  ASSERT_EQ(rec.count("urdf"), 2u);
  for (auto it = rec.lower_bound("urdf"); it != rec.upper_bound("urdf"); ++it) {
    const auto& w = it->second;
    ASSERT_EQ(w.size(), 8u);
    EXPECT_EQ(w[0], "imu_link");
    const Pose& T = want.at(w[1]);
    EXPECT_LT((Vec3(Num(w[2]), Num(w[3]), Num(w[4])) - T.t).norm(), 1e-9);
    EXPECT_LT(RotationError(RotationFromRpy(Num(w[5]), Num(w[6]), Num(w[7])), T.R()), 1e-9) << w[1];
  }
}

TEST(CalibrationExports, AModeWritesOnlyItsSensorsFiles) {
  CalibrationReport cam = JointReport();
  cam.mode = "camera-imu";
  cam.filtered.has_I_L = false;
  cam.sensors.lidar_topic.clear();
  std::vector<std::string> names;
  for (const auto& f : FormatExportFiles(cam)) names.push_back(f.name);
  EXPECT_EQ(names, (std::vector<std::string>{"camchain-imucam.yaml", "tf_static.yaml", "static_transforms.launch",
                                             "extrinsics.urdf"}));
  for (const auto& f : FormatExportFiles(cam)) EXPECT_EQ(f.contents.find("lidar"), std::string::npos) << f.name;

  CalibrationReport lidar = JointReport();
  lidar.mode = "lidar-imu";
  lidar.filtered.has_I_C = false;
  lidar.camera.reset();
  names.clear();
  for (const auto& f : FormatExportFiles(lidar)) names.push_back(f.name);
  EXPECT_EQ(names, (std::vector<std::string>{"lidar-imu.yaml", "tf_static.yaml", "static_transforms.launch",
                                             "extrinsics.urdf"}));
}

TEST(CalibrationExports, FrameNamesFromTheRecordingOrSaidToBeDefaults) {
  std::string note;
  EXPECT_EQ(ExportFrameName("/base/imu_link", "imu", &note), "base/imu_link");
  EXPECT_TRUE(note.empty());
  EXPECT_EQ(ExportFrameName("", "lidar", &note), "lidar");
  EXPECT_NE(note.find("no frame_id"), std::string::npos) << note;
  // A frame id that would break the YAML or the XML is not copied in.
  for (const char* bad : {"cam 0", "a\"b", "x<y>", "a&b", "c:d", "line\nbreak"}) {
    note.clear();
    EXPECT_EQ(ExportFrameName(bad, "camera", &note), "camera") << bad;
    EXPECT_NE(note.find("not a ROS frame name"), std::string::npos) << bad;
  }
  CalibrationReport r = JointReport();
  r.sensors.lidar_frame_id.clear();
  r.sensors.camera_frame_id = "cam 0";
  for (const auto& f : FormatExportFiles(r)) {
    if (f.name == "tf_static.yaml" || f.name == "extrinsics.urdf") {
      EXPECT_NE(f.contents.find("Frame name of the LiDAR: 'lidar': the recording gives no frame_id"),
                std::string::npos)
          << f.contents;
      EXPECT_NE(f.contents.find("camera: 'camera': the recording's frame_id is not a ROS frame name"),
                std::string::npos)
          << f.contents;
    }
  }
}

// A Livox publishes its IMU and its points in one frame: the LiDAR gets a
// frame of its own (the calibrated transform is between the two), and a
// frame id that YAML would read as a boolean, null or number is quoted.
TEST(CalibrationExports, SensorsSharingAFrameIdGetTheirOwnAndYamlTypesStayStrings) {
  CalibrationReport r = JointReport();
  r.sensors.imu_frame_id = "livox_frame";
  r.sensors.lidar_frame_id = "livox_frame";
  r.sensors.camera_frame_id = "livox_frame";
  const auto files = FormatExportFiles(r);
  const std::string dir = TempDir("shared_frame");
  ASSERT_TRUE(WriteExportFiles(dir, r).ok());
  const auto rec = PythonRead(dir);
  std::vector<std::string> children;
  for (auto it = rec.lower_bound("tf"); it != rec.upper_bound("tf"); ++it) {
    EXPECT_EQ(it->second[0], "livox_frame");
    children.push_back(it->second[1]);
  }
  EXPECT_EQ(children, (std::vector<std::string>{"lidar", "camera"}));
  for (const auto& f : files) {
    if (f.name != "tf_static.yaml") continue;
    EXPECT_NE(f.contents.find("LiDAR: 'lidar': the recording's frame_id 'livox_frame' is another sensor's"),
              std::string::npos)
        << f.contents;
  }
  // The IMU's frame is literally "lidar": the LiDAR's fallback is taken too.
  r.sensors.imu_frame_id = "lidar";
  r.sensors.lidar_frame_id = "lidar";
  for (const auto& f : FormatExportFiles(r)) {
    if (f.name == "tf_static.yaml") {
      EXPECT_NE(f.contents.find("child_frame_id: lvicalib_lidar"), std::string::npos);
    }
  }
  // YAML 1.1 would read these as a boolean, a null and a number.
  for (const char* id : {"on", "Null", "123"}) {
    r.sensors.imu_frame_id = id;
    r.sensors.lidar_frame_id = "os_lidar";
    const std::string d = TempDir(std::string("yaml_type_") + id);
    ASSERT_TRUE(WriteExportFiles(d, r).ok());
    const auto got = PythonRead(d);
    ASSERT_EQ(got.count("tf"), 2u) << id;
    EXPECT_EQ(got.find("tf")->second[0], id);
  }
}

TEST(CalibrationExports, TheSmoothedSolutionIsExportedElseTheFilteredAndASuspectRunSaysSo) {
  CalibrationReport r = JointReport();
  r.quality_warnings = {"joint: 14 % of camera-IMU updates gated"};
  for (const auto& f : FormatExportFiles(r)) {
    EXPECT_NE(f.contents.find("from the filtered solution"), std::string::npos) << f.name;
    EXPECT_NE(f.contents.find("WARNING: the run failed 1 quality check(s)"), std::string::npos) << f.name;
  }
  BatchSolution b;
  b.mode = CalibrationMode::kJoint;
  b.T_I_C = Plus(r.filtered.T_I_C, (Vec6() << 1e-3, 0, 0, 0, 2e-3, 0).finished());
  b.T_I_L = Plus(r.filtered.T_I_L, (Vec6() << 0, -1e-3, 0, 0, 0, 3e-3).finished());
  b.dt_I_C_s = 0.0111;
  b.dt_I_L_s = 0.0022;
  r.smoothed = b;
  r.quality_warnings.clear();
  const std::string dir = TempDir("smoothed");
  ASSERT_TRUE(WriteExportFiles(dir, r).ok());
  auto chain = LoadCameraChain(dir + "/camchain-imucam.yaml");
  ASSERT_TRUE(chain.ok()) << chain.status().message();
  EXPECT_LT(RotationError(chain->cameras[0].T_C_I->Inverse().R(), b.T_I_C.R()), 1e-12);
  EXPECT_LT((chain->cameras[0].T_C_I->Inverse().t - b.T_I_C.t).norm(), 1e-12);
  EXPECT_EQ(chain->cameras[0].timeshift_cam_imu_s, 0.0111);
  for (const auto& f : FormatExportFiles(r)) {
    EXPECT_NE(f.contents.find("from the smoothed (batch) solution"), std::string::npos) << f.name;
    EXPECT_EQ(f.contents.find("WARNING"), std::string::npos) << f.name;
  }
}

TEST(CalibrationExports, AnUnwritableFolderIsAnErrorNamingTheFile) {
  const std::string dir = TempDir("unwritable") + "/missing/folder";
  auto written = WriteExportFiles(dir, JointReport());
  ASSERT_FALSE(written.ok());
  EXPECT_NE(written.status().message().find(dir + "/camchain-imucam.yaml"), std::string::npos)
      << written.status().message();
}

}  // namespace
}  // namespace lvicalib
