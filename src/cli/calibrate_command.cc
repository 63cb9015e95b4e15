// lvicalib calibrate: the filtered solution. This first version runs the
// camera-IMU mode end to end (front-end, initialization without a guess, the
// EKF); the LiDAR families are wired in by the next step of issue 5.
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include <gflags/gflags.h>

#include "common_flags.h"
#include "lvicalib/config/camchain.h"
#include "lvicalib/config/ground_truth.h"
#include "lvicalib/config/imu_config.h"
#include "lvicalib/config/rig_config.h"
#include "lvicalib/config/target_config.h"
#include "lvicalib/ekf/extrinsic_ekf.h"
#include "lvicalib/ekf/initialization.h"
#include "lvicalib/frontend/camera_frontend.h"
#include "lvicalib/imu_integration.h"
#include "lvicalib/logging.h"
#include "lvicalib/progress.h"

DEFINE_string(mode, "camera-imu", "Calibration mode: camera-imu (joint and lidar-imu: next step).");
DEFINE_string(ground_truth, "", "gt.yaml of a simulated recording: adds error rows.");
DEFINE_double(camera_rate, 10.0, "Camera frames per second used (0: all).");

namespace lvicalib::cli {
namespace {

constexpr double kDeg = 180.0 / M_PI;

std::string Row(const char* name, const Pose& T, const Vec6* sigma) {
  const Vec3 rpy = RpyFromRotation(T.R()) * kDeg;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%-26s %9.4f %9.4f %9.4f %9.2f %9.2f %9.2f", name, rpy.x(), rpy.y(), rpy.z(),
                1e3 * T.t.x(), 1e3 * T.t.y(), 1e3 * T.t.z());
  std::string s = buf;
  if (sigma) {
    std::snprintf(buf, sizeof(buf), "\n%-26s %9.4f %9.4f %9.4f %9.2f %9.2f %9.2f", "  1-sigma", (*sigma)(0) * kDeg,
                  (*sigma)(1) * kDeg, (*sigma)(2) * kDeg, 1e3 * (*sigma)(3), 1e3 * (*sigma)(4), 1e3 * (*sigma)(5));
    s += buf;
  }
  return s;
}

}  // namespace

int RunCalibrate() {
  if (FLAGS_bag.empty() || FLAGS_cam.empty() || FLAGS_imu.empty() || FLAGS_target.empty() || FLAGS_out.empty()) {
    return Fail(Status::Error("lvicalib calibrate: --bag, --cam, --imu, --target and --out are required"));
  }
  if (FLAGS_mode != "camera-imu") {
    return Fail(Status::Error("--mode " + FLAGS_mode +
                              ": only camera-imu is wired to the front-ends yet (joint and lidar-imu come next)"));
  }
  auto imu_cfg = LoadImuConfig(FLAGS_imu);
  if (!imu_cfg.ok()) return Fail(imu_cfg.status());
  double gravity = 9.81;
  if (!FLAGS_rig.empty()) {
    auto rig = LoadRigConfig(FLAGS_rig);
    if (!rig.ok()) return Fail(rig.status());
    gravity = rig->gravity_m_s2;
  }
  auto in = OpenCameraInputs();
  if (!in.ok()) return Fail(in.status());
  const CameraConfig& cam = in->camera();
  const CheckerboardTarget& target = in->target;

  // Front-end.
  CameraFrontendOptions o;
  o.max_rate_hz = FLAGS_camera_rate;
  o.cache_dir = DetectionCacheDir();
  auto fe = CameraFrontend::Create(cam, target, o);
  if (!fe.ok()) return Fail(fe.status());
  CameraFrontendSummary summary;
  auto frames = fe->ProcessRecording(*in->source, in->topic, &summary);
  if (!frames.ok()) return Fail(frames.status());
  std::vector<const CameraFrame*> accepted;
  for (const auto& f : *frames) {
    if (f.verdict == FrameVerdict::kAccepted) accepted.push_back(&f);
  }
  std::printf("camera: %s\n", summary.Describe().c_str());
  if (accepted.size() < 20) {
    return Fail(Status::Error(FLAGS_bag + ": only " + std::to_string(accepted.size()) +
                              " frames with the whole board: the camera cannot be calibrated"));
  }

  // IMU and initialization.
  std::vector<ImuSample> imu;
  {
    StreamRequest req;
    req.imu_topic = imu_cfg->rostopic;
    StreamHandlers h;
    h.on_imu = [&](const ImuSample& s) { imu.push_back(s); };
    const Status st = in->source->Read(req, h, nullptr);
    if (!st.ok()) return Fail(st);
  }
  auto still = EstimateStillStart(imu, gravity);
  if (!still.ok()) return Fail(still.status().WithContext(FLAGS_bag + " '" + imu_cfg->rostopic + "'"));
  auto gyro = IntegrateGyro(imu, still->b_g);
  if (!gyro.ok()) return Fail(gyro.status());
  std::vector<RelativeRotationPair> pairs;
  for (size_t a = 0, b = 1; b < accepted.size(); ++b) {
    if (accepted[b]->stamp_ns - accepted[a]->stamp_ns < 300000000) continue;
    if (gyro->Covers(accepted[a]->stamp_ns) && gyro->Covers(accepted[b]->stamp_ns)) {
      pairs.push_back({gyro->At(accepted[a]->stamp_ns).q.conjugate() * gyro->At(accepted[b]->stamp_ns).q,
                       accepted[a]->board.T_C_B.q * accepted[b]->board.T_C_B.q.conjugate()});
    }
    a = b;
  }
  auto hand_eye = HandEyeRotation(pairs);
  if (!hand_eye.ok()) return Fail(hand_eye.status().WithContext(FLAGS_bag));
  LOG(INFO) << "hand-eye R_I_C from " << hand_eye->pairs << " pairs, residual " << hand_eye->rms_deg << " deg";

  // The filter starts at the first accepted frame, W = the board frame B.
  const CameraFrame& f0 = *accepted.front();
  const Pose T_I_C0(hand_eye->q_I_X, cam.T_C_I ? cam.T_C_I->Inverse().t : Vec3::Zero());
  ImuState x0;
  x0.nav.T_W_I = f0.board.T_C_B.Inverse() * T_I_C0.Inverse();
  x0.b_g = still->b_g;
  const bool starts_still = NsToSeconds(f0.stamp_ns - imu.front().t_ns) < still->duration_s;
  // Gravity in I at the first frame, from the gyro since the still start.
  const Vec3 g_I0 = gyro->At(f0.stamp_ns).q.conjugate() * (gyro->At(imu.front().t_ns).q * still->g_I);
  ExtrinsicEkf::MatX P0 = ExtrinsicEkf::MatX::Zero();
  const double d = 1.0 / kDeg;
  P0.diagonal().head<29>() << Vec3::Constant(std::pow(2 * d, 2)), Vec3::Constant(0.09),
      Vec3::Constant(starts_still ? 1e-4 : 1.0), Vec3::Constant(1e-6), Vec3::Constant(0.04),
      Eigen::Vector2d::Constant(std::pow(2 * d, 2)), Vec3::Constant(std::pow(2 * d, 2)), Vec3::Constant(0.09),
      Vec3::Constant(1.0), Vec3::Constant(1.0);
  const ImuNoise noise{imu_cfg->gyroscope_noise_density, imu_cfg->gyroscope_random_walk,
                       imu_cfg->accelerometer_noise_density, imu_cfg->accelerometer_random_walk};
  ExtrinsicEkf ekf(x0, x0.nav.T_W_I.q * g_I0, T_I_C0, Pose(), P0, noise, ExtrinsicEkf::Options{});

  // Propagate through the IMU samples, splitting the interval that holds an
  // image at the image's stamp (measurements interpolated linearly).
  std::vector<Vec3> X_B(target.NumCorners());
  for (int i = 0; i < target.NumCorners(); ++i) X_B[i] = target.CornerInBoard(i);
  size_t next = 1;
  Progress progress("filtering", static_cast<int64_t>(accepted.size()));
  for (size_t k = 0; k + 1 < imu.size() && next < accepted.size(); ++k) {
    if (imu[k + 1].t_ns <= f0.stamp_ns) continue;
    ImuSample a = imu[k];
    if (a.t_ns < f0.stamp_ns) {  // start exactly at the first frame
      const double w = NsToSeconds(f0.stamp_ns - a.t_ns) / NsToSeconds(imu[k + 1].t_ns - a.t_ns);
      a.omega_I += w * (imu[k + 1].omega_I - a.omega_I);
      a.accel_I += w * (imu[k + 1].accel_I - a.accel_I);
      a.t_ns = f0.stamp_ns;
    }
    while (next < accepted.size() && accepted[next]->stamp_ns <= imu[k + 1].t_ns) {
      const CameraFrame& f = *accepted[next];
      ImuSample m = a;
      const double w = NsToSeconds(f.stamp_ns - a.t_ns) / std::max(1e-12, NsToSeconds(imu[k + 1].t_ns - a.t_ns));
      m.omega_I += w * (imu[k + 1].omega_I - a.omega_I);
      m.accel_I += w * (imu[k + 1].accel_I - a.accel_I);
      m.t_ns = f.stamp_ns;
      if (m.t_ns > a.t_ns) ekf.Propagate(a, m);
      a = m;
      ekf.UpdateCorners(fe->camera(), X_B, f.corners_px);
      progress.Update(static_cast<int64_t>(++next));
    }
    if (imu[k + 1].t_ns > a.t_ns) ekf.Propagate(a, imu[k + 1]);
  }
  progress.Finish();

  const Pose T_I_C = ekf.T_I_C();
  const Vec6 sigma = ekf.P().block<6, 6>(ExtrinsicEkf::kC, ExtrinsicEkf::kC).diagonal().cwiseSqrt();
  std::system(("mkdir -p '" + FLAGS_out + "'").c_str());
  {
    std::ofstream y(FLAGS_out + "/results.yaml");
    const Eigen::Matrix4d M = T_I_C.Matrix();
    const Vec3 rpy = RpyFromRotation(T_I_C.R()) * kDeg;
    y.precision(12);
    y << "# lvicalib calibrate, mode " << FLAGS_mode << ". T_A_B: pose of B in A, p_A = T_A_B p_B.\n"
      << "# rpy_xyz: [roll, pitch, yaw] degrees (R = Rz Ry Rx), then [x, y, z] metres; sigma: 1-sigma.\n"
      << "filtered:\n  T_I_C:\n";
    for (int r = 0; r < 4; ++r) {
      y << "    - [" << M(r, 0) << ", " << M(r, 1) << ", " << M(r, 2) << ", " << M(r, 3) << "]\n";
    }
    y << "  rpy_xyz_I_C: [" << rpy.x() << ", " << rpy.y() << ", " << rpy.z() << ", " << T_I_C.t.x() << ", "
      << T_I_C.t.y() << ", " << T_I_C.t.z() << "]\n  sigma_I_C: [" << sigma(0) * kDeg << ", " << sigma(1) * kDeg
      << ", " << sigma(2) * kDeg << ", " << sigma(3) << ", " << sigma(4) << ", " << sigma(5) << "]\n"
      << "  gyro_bias: [" << ekf.imu().b_g.x() << ", " << ekf.imu().b_g.y() << ", " << ekf.imu().b_g.z() << "]\n"
      << "  accel_bias: [" << ekf.imu().b_a.x() << ", " << ekf.imu().b_a.y() << ", " << ekf.imu().b_a.z() << "]\n";
    if (!y) return Fail(Status::Error(FLAGS_out + "/results.yaml: cannot write"));
  }
  std::printf("\n%-26s %9s %9s %9s %9s %9s %9s\n", "T_I_C", "roll deg", "pitch deg", "yaw deg", "x mm", "y mm", "z mm");
  std::printf("%s\n", Row("filtered (camera-imu)", T_I_C, &sigma).c_str());
  if (!FLAGS_ground_truth.empty()) {
    auto gt = LoadGroundTruth(FLAGS_ground_truth);
    if (!gt.ok()) return Fail(gt.status());
    std::printf("%s\n", Row("truth", gt->T_I_C, nullptr).c_str());
    const PoseError e = ErrorOf(T_I_C, gt->T_I_C);
    std::printf("error: %.4f deg, %.2f mm (%d updates, %d gated)\n", e.rotation_deg, 1e3 * e.translation_m,
                ekf.updates(), ekf.rejected());
  }
  std::printf("Wrote %s/results.yaml\n", FLAGS_out.c_str());
  return 0;
}

}  // namespace lvicalib::cli
