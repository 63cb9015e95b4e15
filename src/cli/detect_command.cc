// lvicalib detect: runs the front-ends alone, so users can see whether their
// data is usable before calibrating.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>

#include <gflags/gflags.h>

#include "lvicalib/calib/lidar_odometry.h"
#include "lvicalib/config/camchain.h"
#include "lvicalib/config/imu_config.h"
#include "lvicalib/config/rig_config.h"
#include "lvicalib/config/target_config.h"
#include "lvicalib/frontend/board_order.h"
#include "lvicalib/frontend/camera_frontend.h"
#include "lvicalib/frontend/board_plane.h"
#include "lvicalib/frontend/overlay.h"
#include "lvicalib/frontend/scan_matcher.h"
#include "lvicalib/frontend/scan_preprocess.h"
#include "lvicalib/imu_integration.h"
#include "common_flags.h"
#include "log_routing.h"
#include "lvicalib/logging.h"
#include "lvicalib/output_files.h"
#include "lvicalib/progress.h"

DEFINE_int32(every_nth, 1, "Process every Nth camera frame.");
DEFINE_double(max_rate, 0.0, "Process at most this many camera frames per second (0: all).");
DEFINE_double(max_reproj_px, 1.0, "Reject frames whose reprojection RMS exceeds this (px).");
DEFINE_string(method, "classic", "Corner detector: classic (default) or sb.");
DEFINE_int32(overlays, 4, "Number of overlay images to write.");

namespace lvicalib::cli {
namespace {

// Every output of a run is written to its temporary name and renamed into
// place only when the whole run has succeeded: a refusal halfway (a LiDAR
// topic that cannot be read after the camera's files were written) leaves
// --out as it was.
using PendingOutputs = std::vector<std::unique_ptr<OutputFile>>;

Status CommitAll(PendingOutputs* pending) {
  for (auto& f : *pending) LVICALIB_RETURN_IF_ERROR(f->Commit());
  pending->clear();
  return Status::Ok();
}

Status WriteCameraOutputs(const std::vector<CameraFrame>& frames, PendingOutputs* pending) {
  const std::string corners_path = FLAGS_out + "/corners.csv", poses_path = FLAGS_out + "/board_poses.csv";
  auto corners_file = OutputFile::Create(corners_path);
  if (!corners_file.ok()) return corners_file.status();
  auto poses_file = OutputFile::Create(poses_path);
  if (!poses_file.ok()) return poses_file.status();
  FILE* corners = (*corners_file)->stream();
  FILE* poses = (*poses_file)->stream();
  std::fprintf(corners, "stamp_ns,corner_id,u,v\n");
  std::fprintf(poses, "stamp_ns,reproj_rms_px,tx,ty,tz,qx,qy,qz,qw\n");
  for (const auto& f : frames) {
    if (f.verdict != FrameVerdict::kAccepted) continue;
    for (size_t i = 0; i < f.corners_px.size(); ++i) {
      std::fprintf(corners, "%lld,%d,%.4f,%.4f\n", static_cast<long long>(f.stamp_ns), CornerId(f, i),
                   f.corners_px[i].x(), f.corners_px[i].y());
    }
    const Pose& T = f.board.T_C_B;
    std::fprintf(poses, "%lld,%.5f,%.9f,%.9f,%.9f,%.12f,%.12f,%.12f,%.12f\n",
                 static_cast<long long>(f.stamp_ns), f.board.rms_px, T.t.x(), T.t.y(), T.t.z(), T.q.x(),
                 T.q.y(), T.q.z(), T.q.w());
  }
  pending->push_back(std::move(corners_file).value());
  pending->push_back(std::move(poses_file).value());
  return Status::Ok();
}

Status WriteOverlays(SensorSource& source, const std::string& topic, const std::vector<CameraFrame>& frames,
                     const BoardTarget& target, PendingOutputs* pending) {
  std::map<int64_t, const CameraFrame*> wanted;
  std::vector<const CameraFrame*> accepted, rejected;
  for (const auto& f : frames) {
    if (f.verdict == FrameVerdict::kAccepted) accepted.push_back(&f);
    if (f.verdict == FrameVerdict::kNoBoard || f.verdict == FrameVerdict::kReprojection) rejected.push_back(&f);
  }
  const int n = std::max(0, FLAGS_overlays);
  for (int i = 0; i < n && !accepted.empty(); ++i) {
    const CameraFrame* f = accepted[accepted.size() * i / std::max(1, n)];
    wanted[f->stamp_ns] = f;
  }
  if (n > 0 && !rejected.empty()) wanted[rejected.front()->stamp_ns] = rejected.front();
  if (wanted.empty()) return Status::Ok();
  StreamRequest req;
  req.camera_topics = {topic};
  Status status;
  StreamHandlers h;
  h.on_image = [&](ImageMessage&& m) {
    auto it = wanted.find(m.stamp_ns);
    if (it == wanted.end() || !status.ok()) return;
    const std::string path = FLAGS_out + "/overlay_" + std::to_string(m.stamp_ns) + ".png";
    auto png = RenderCornerOverlayPng(m, *it->second, target, path);
    if (!png.ok()) {
      status = png.status();
      return;
    }
    auto file = OutputFile::Create(path);
    if (!file.ok()) {
      status = file.status();
      return;
    }
    status = (*file)->Write(png->data(), png->size());
    if (status.ok()) status = (*file)->Close();  // up to --overlays files wait for the commit
    pending->push_back(std::move(file).value());
  };
  LVICALIB_RETURN_IF_ERROR(source.Read(req, h, nullptr));
  return status;
}

Status RunLidar(SensorSource& source, const std::vector<CameraFrame>& frames, PendingOutputs* pending) {
  RigConfig rig;
  if (!FLAGS_rig.empty()) {
    auto r = LoadRigConfig(FLAGS_rig);
    if (!r.ok()) return r.status();
    rig = *r;
  }
  // Rotation-only deskew from the gyro when the IMU and a T_I_L prior are known.
  std::optional<PoseTrajectory> gyro;
  Pose T_I_L;
  if (!FLAGS_imu.empty() && rig.prior_T_I_L) {
    auto imu = LoadImuConfig(FLAGS_imu);
    if (!imu.ok()) return imu.status();
    std::vector<ImuSample> samples;
    StreamRequest req;
    req.imu_topic = imu->rostopic;
    StreamHandlers h;
    h.on_imu = [&](const ImuSample& s) { samples.push_back(s); };
    LVICALIB_RETURN_IF_ERROR(source.Read(req, h, nullptr));
    StillStartOptions still;
    still.gyroscope_noise_density = imu->gyroscope_noise_density;
    still.accelerometer_noise_density = imu->accelerometer_noise_density;
    auto traj = IntegrateGyro(samples, GyroBiasFromStillStart(samples, still));
    if (!traj.ok()) return traj.status().WithContext(FLAGS_bag + " '" + imu->rostopic + "'");
    gyro = std::move(traj).value();
    T_I_L = rig.prior_T_I_L->T_I_X;
    std::printf("LiDAR sweeps are deskewed by the gyro rotation (T_I_L from %s)\n", FLAGS_rig.c_str());
  } else {
    LOG(WARNING) << "LiDAR sweeps are not deskewed (that needs --imu and a priors.T_I_L in --rig)";
  }
  LidarOdometryOptions lo;
  lo.filter.min_range_m = rig.lidar_min_range_m;
  lo.filter.max_range_m = rig.lidar_max_range_m;
  // Board planes, when the board can be predicted: both extrinsic priors and
  // the board's outline are in the rig YAML.
  const bool planes = rig.prior_T_I_L && rig.prior_T_I_C && rig.board_extent_m;
  std::unique_ptr<OutputFile> plane_file;
  FILE* plane_out = nullptr;
  std::vector<const CameraFrame*> accepted;
  for (const auto& f : frames) {
    if (f.verdict == FrameVerdict::kAccepted) accepted.push_back(&f);
  }
  BoardExtent extent;
  if (planes) {
    const auto& e = *rig.board_extent_m;
    extent = BoardExtent{e[0], e[1], e[2], e[3]};
    auto f = OutputFile::Create(FLAGS_out + "/board_planes.csv");
    if (!f.ok()) return f.status();
    plane_file = std::move(f).value();
    plane_out = plane_file->stream();
    std::fprintf(plane_out, "# board plane in the deskewed scan: n_L^T x + d_L = 0, n_L towards the LiDAR\n"
                            "stamp_ns,image_stamp_ns,nx,ny,nz,d_m,inliers,rms_m\n");
  } else {
    std::printf("no board planes: they need priors.T_I_L, priors.T_I_C and board_extent_m in the rig YAML\n");
  }
  int64_t plane_found = 0, plane_missed = 0, no_image = 0;
  auto on_deskewed = [&](const LidarScan& scan) {
    if (plane_out == nullptr) return;
    // The nearest accepted image within 50 ms.
    const CameraFrame* best = NearestFrame(accepted, scan.stamp_ns, 50000000);
    if (best == nullptr) {
      ++no_image;
      return;
    }
    Pose rel;  // rotation of I between the scan and the image, from the gyro
    if (gyro && gyro->Covers(scan.stamp_ns) && gyro->Covers(best->stamp_ns)) {
      rel = gyro->At(scan.stamp_ns).Inverse() * gyro->At(best->stamp_ns);
    }
    const Pose T_Lk_Cj = rig.prior_T_I_L->T_I_X.Inverse() * rel * rig.prior_T_I_C->T_I_X;
    auto plane = ExtractBoardPlane(ScanPointsL(scan), PredictBoard(T_Lk_Cj, best->board.T_C_B, extent),
                                   BoardPlaneOptions{});
    if (plane.ok()) {
      ++plane_found;
      std::fprintf(plane_out, "%lld,%lld,%.9f,%.9f,%.9f,%.6f,%zu,%.5f\n", static_cast<long long>(scan.stamp_ns),
                   static_cast<long long>(best->stamp_ns), plane->n_L.x(), plane->n_L.y(), plane->n_L.z(),
                   plane->d_L, plane->inliers.size(), plane->rms_m);
    } else {
      ++plane_missed;
      LOG_FIRST_N(INFO, 3) << "scan " << scan.stamp_ns << ": no board plane: " << plane.status().message();
    }
  };
  auto odo = RunLidarOdometry(source, FLAGS_lidar_topic, rig.lidar_time, gyro ? &*gyro : nullptr,
                              gyro ? &T_I_L : nullptr, lo, on_deskewed);
  if (!odo.ok()) return odo.status();
  if (odo->matches.empty()) {
    return Status::Error(FLAGS_bag + " '" + FLAGS_lidar_topic + "': no sweep could be matched (" +
                         odo->Describe() + ")");
  }
  if (plane_file) pending->push_back(std::move(plane_file));
  auto odo_file = OutputFile::Create(FLAGS_out + "/lidar_odometry.csv");
  if (!odo_file.ok()) return odo_file.status();
  FILE* out = (*odo_file)->stream();
  std::fprintf(out, "# T_L1_Lk: pose of scan k in the first scan's LiDAR frame; fitness: mean squared "
                    "point-to-plane residual (m^2)\nstamp_ns,tx,ty,tz,qx,qy,qz,qw,fitness\n");
  for (const ScanMatch& m : odo->matches) {
    const Pose& T = m.T_L1_Lk;
    std::fprintf(out, "%lld,%.9f,%.9f,%.9f,%.12f,%.12f,%.12f,%.12f,%.3g\n", static_cast<long long>(m.stamp_ns),
                 T.t.x(), T.t.y(), T.t.z(), T.q.x(), T.q.y(), T.q.z(), T.q.w(), m.fitness_m2);
  }
  pending->push_back(std::move(odo_file).value());
  std::printf("LiDAR '%s': %s; per-point time %s\n", FLAGS_lidar_topic.c_str(), odo->Describe().c_str(),
              odo->time_used.Describe().c_str());
  if (planes) {
    std::printf("board planes: %lld found, %lld scans without a plane, %lld without an image within 50 ms\n",
                static_cast<long long>(plane_found), static_cast<long long>(plane_missed),
                static_cast<long long>(no_image));
  }
  return Status::Ok();
}

}  // namespace

int RunDetect() {
  if (Status st = UseRigFilePaths(); !st.ok()) return Fail(st);
  if (FLAGS_bag.empty() || FLAGS_cam.empty() || FLAGS_target.empty() || FLAGS_out.empty()) {
    return Fail(Status::Error("lvicalib detect: --bag, --cam, --target and --out are required"));
  }
  if (Status st = PrepareOutputFolder(
          FLAGS_out, OutputFolderOptions{FLAGS_force, {"corners.csv", "board_poses.csv", "overlay_<stamp>.png",
                                                        "board_planes.csv", "lidar_odometry.csv", kLogFileName}});
      !st.ok()) {
    return Fail(st);
  }
  if (Status st = LogToFile(FLAGS_out + "/" + kLogFileName); !st.ok()) return Fail(st);
  auto in = OpenCameraInputs();
  if (!in.ok()) return Fail(in.status());
  SensorSource& source = *in->source;
  const std::string& topic = in->topic;
  if (!FLAGS_imu.empty()) {
    // Checked now, not after the camera's pass: a wrong --imu is refused at once.
    auto imu_cfg = LoadImuConfig(FLAGS_imu);
    if (!imu_cfg.ok()) return Fail(imu_cfg.status());
    if (Status st = CheckTopic(source.Topics(), source.path(), imu_cfg->rostopic, {kImuType}); !st.ok()) {
      return Fail(st);
    }
  }
  const BoardTarget& target = in->target;
  CameraFrontendOptions o;
  o.every_nth = FLAGS_every_nth;
  o.max_rate_hz = FLAGS_max_rate;
  o.max_reproj_rms_px = FLAGS_max_reproj_px;
  o.cache_dir = DetectionCacheDir();
  if (FLAGS_method == "sb") {
    o.detector.method = CornerMethod::kSectorBased;
  } else if (FLAGS_method != "classic") {
    return Fail(Status::Error("--method should be classic or sb, but is '" + FLAGS_method + "'"));
  }
  auto fe = CameraFrontend::Create(in->camera(), target, o);
  if (!fe.ok()) return Fail(fe.status());
  CameraFrontendSummary summary;
  auto frames = fe->ProcessRecording(source, topic, &summary);
  if (!frames.ok()) return Fail(frames.status());
  if (!target.IsAprilGrid() && !BoardOrderIsUnambiguous(target, nullptr)) {
    // No IMU here: the camera's own continuity (board_order.h).
    const BoardOrderSummary order = ResolveBoardOrder(target, nullptr, BoardOrderOptions{}, &*frames);
    std::printf("camera '%s': %s\n", topic.c_str(), order.Describe().c_str());
  }
  PendingOutputs pending;
  Status st = WriteCameraOutputs(*frames, &pending);
  if (!st.ok()) return Fail(st);
  std::printf("camera '%s': %s\n", topic.c_str(), summary.Describe().c_str());
  st = WriteOverlays(source, topic, *frames, target, &pending);
  if (!st.ok()) return Fail(st);
  if (summary.Count(FrameVerdict::kAccepted) == 0) {
    LOG(WARNING) << "no frame with an accepted board: the camera cannot be calibrated from this recording";
  }
  if (!FLAGS_lidar_topic.empty()) {
    st = RunLidar(source, *frames, &pending);
    if (!st.ok()) return Fail(st);
  }
  st = CommitAll(&pending);
  if (!st.ok()) return Fail(st);
  std::printf("Wrote %s/corners.csv, board_poses.csv%s and overlay images\n", FLAGS_out.c_str(),
              FLAGS_lidar_topic.empty() ? "" : ", lidar_odometry.csv");
  return 0;
}

}  // namespace lvicalib::cli
