// lvicalib calibrate: front-ends, initialization without a guess, the EKF
// (modes joint, camera-imu, lidar-imu; --compare-individual runs the
// individual modes beside the joint one), results.yaml, the history CSV and
// the terminal table.
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include <gflags/gflags.h>

#include "common_flags.h"
#include "lvicalib/calib/batch_refinement.h"
#include "lvicalib/calib/calibration_report.h"
#include "lvicalib/calib/extrinsic_filter_run.h"
#include "lvicalib/calib/extrinsic_init.h"
#include "lvicalib/calib/imu_gaps.h"
#include "lvicalib/calib/quality_checks.h"
#include "lvicalib/calib/time_offset_init.h"
#include "lvicalib/config/ground_truth.h"
#include "lvicalib/config/imu_config.h"
#include "lvicalib/config/rig_config.h"
#include "lvicalib/imu_integration.h"
#include "lvicalib/io/sweep_store.h"
#include "lvicalib/logging.h"
#include "lvicalib/output_files.h"

DEFINE_string(mode, "joint", "Calibration mode: joint, camera-imu or lidar-imu.");
DEFINE_string(plane_noise, "independent",
              "Board-plane noise model (FilterRunOptions::PlaneNoiseModel): independent (default; floored "
              "sigmas, n and d independent) or coupled (full covariances from the fit statistics; for studies).");
DEFINE_bool(odometry_drift, false,
            "The filter carries the LiDAR odometry's drift as a state, a random walk stepping at each keyframe "
            "(ExtrinsicEkf::Options::model_odometry_drift; for studies). Off (the default): each scan pose is "
            "independent, the paper's form.");
DEFINE_string(batch_scan_pose_reference, "first",
              "The same for the batch's scan-pose factors (BatchOptions::scan_pose_reference): first (default; "
              "long baselines, the drift taken up by the correlation inflation) or previous (for studies).");
DEFINE_bool(compare_individual, false, "Also run the individual camera-imu and lidar-imu modes and report them.");
DEFINE_string(ground_truth, "", "gt.yaml of a simulated recording: adds error rows.");
DEFINE_double(camera_rate, 10.0, "Camera frames per second used (0: all).");
DEFINE_double(init_window, 20.0, "Seconds of motion used for the hand-eye rotation of the LiDAR.");
DEFINE_double(pixel_sigma, 0.0, "Corner noise (px, 1-sigma); 0: from the detections (1.5 x the median PnP RMS, "
                                "at least 0.05 px).");
DEFINE_bool(no_batch, false, "Skip the Ceres batch refinement (filtered solution only).");
DEFINE_bool(check_covariance, false,
            "Diagnostic: also compute ceres::Covariance (SuiteSparseQR) and write the largest difference from the "
            "batch's covariance, in sigma_i sigma_j, to results.yaml (covariance_check_vs_ceres).");
DEFINE_string(linear_solver, "", "Batch linear solver: sparse_normal_cholesky or sparse_schur (default: the rig's "
                                 "solver.linear_solver).");
DEFINE_bool(fixed_time_offsets, false,
            "Hold the clock offsets dt_I_C and dt_I_L at their priors (the camchain's timeshift_cam_imu, else 0) "
            "instead of estimating them.");
DEFINE_double(time_offset_sigma, 0.005,
              "1-sigma (s) of the initial clock offsets in the EKF and of the camchain's timeshift_cam_imu as a "
              "prior: ten times the rate correlation's error on the simulator's suites, so the filter decides.");
DEFINE_double(max_time_offset, 0.5, "Clock offsets searched by rate correlation, s (either sign).");
DEFINE_double(max_gated_share, 0.1,
              "Quality check: a family's share of EKF updates refused by the gate above which the run is suspect "
              "(a consistent filter gates 0.1 %).");
DEFINE_double(max_whitened_rms, 3.0,
              "Quality check: a family's batch residual RMS in units of its assumed noise above which the run is "
              "suspect.");
DEFINE_double(max_filter_smoother_sigmas, 3.0,
              "Quality check: |smoothed - filtered| per DoF, in the filter's 1-sigma, above which the run is "
              "suspect.");
DEFINE_double(sweep_store_gb, 1.5,
              "Memory for the LiDAR sweeps decoded once and read from memory by every later pass, GB "
              "(io/sweep_store.h); a recording that does not fit is read from the file at every pass; 0: off.");
DEFINE_int32(outer_iterations, 3, "Batch outer iterations (re-deskew and re-match the sweeps, re-solve).");

namespace lvicalib::cli {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
/// Exit code of a run that wrote its results but failed a quality check.
constexpr int kExitSuspect = 3;

struct Inputs {
  std::optional<CameraInputs> camera;
  std::unique_ptr<SensorSource> own_source;  // when there is no camera
  SensorSource* source = nullptr;
  RigConfig rig;
  ImuConfig imu_cfg;
  std::string lidar_topic;
};

Status Open(bool need_camera, bool need_lidar, Inputs* in) {
  auto imu_cfg = LoadImuConfig(FLAGS_imu);
  if (!imu_cfg.ok()) return imu_cfg.status();
  in->imu_cfg = *imu_cfg;
  if (!FLAGS_rig.empty()) {
    auto rig = LoadRigConfig(FLAGS_rig);
    if (!rig.ok()) return rig.status();
    in->rig = *rig;
  }
  if (need_camera) {
    if (FLAGS_cam.empty() || FLAGS_target.empty()) {
      return Status::Error("the camera modes need --cam camchain.yaml and --target target.yaml");
    }
    auto c = OpenCameraInputs();
    if (!c.ok()) return c.status();
    in->camera = std::move(c).value();
    in->source = in->camera->source.get();
  } else {
    auto s = OpenRecording(FLAGS_bag);
    if (!s.ok()) return s.status();
    in->own_source = std::move(s).value();
    in->source = in->own_source.get();
  }
  const auto topics = in->source->Topics();
  LVICALIB_RETURN_IF_ERROR(CheckTopic(topics, FLAGS_bag, in->imu_cfg.rostopic, {kImuType}));
  in->lidar_topic = !FLAGS_lidar_topic.empty() ? FLAGS_lidar_topic : in->rig.lidar_topic;
  if (need_lidar) {
    if (in->lidar_topic.empty()) {
      return Status::Error("mode " + FLAGS_mode + " needs the LiDAR: give --lidar-topic (or lidar.topic in --rig)");
    }
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics, FLAGS_bag, in->lidar_topic, {kPointCloud2Type}));
  }
  return Status::Ok();
}

// The rotation by hand-eye (or, when the motion cannot give it, the rig's
// prior, with a warning); the translation from the prior, else zero.
Status InitialExtrinsic(const StatusOr<HandEyeResult>& he, const std::optional<ExtrinsicPrior>& prior,
                        const char* name, Pose* T, Vec6* sigma) {
  *T = Pose();
  if (he.ok()) {
    std::printf("hand-eye %s: %d pairs, residual %.3f deg\n", name, he->pairs, he->rms_deg);
    T->q = he->q_I_X;
    if (prior) {
      // A prior the data contradict: 3 sigma of the prior's rotation and of
      // the hand-eye's per-pair residual (a bound on its own error) together.
      // Starting from either would end confidently wrong (the outside probe:
      // a prior 100 deg off with a tight sigma gave T_I_L 110 deg off).
      const double angle_deg = AngleBetween(he->q_I_X, prior->T_I_X.q) / kDegToRad;
      const double sigma_deg = std::hypot(prior->sigma.head<3>().norm() / kDegToRad, he->rms_deg);
      // 3 sigma: the bound the quality checks use; checked with correct
      // priors of 0.05 deg sigma on the short and unsynchronised suites.
      constexpr double kPriorAgreementSigmas = 3.0;
      if (angle_deg > kPriorAgreementSigmas * sigma_deg) {
        char why[400];
        std::snprintf(why, sizeof(why),
                      "%s: the rig YAML's prior %s is %.2f deg from the hand-eye rotation of the data (%d pairs, "
                      "residual %.3f deg), more than 3 sigma (%.2f deg): the prior is wrong (frames, units, or "
                      "its direction: T_I_X maps X into I) or its sigma is too tight",
                      FLAGS_rig.c_str(), name, angle_deg, he->pairs, he->rms_deg,
                      kPriorAgreementSigmas * sigma_deg);
        return Status::Error(why);
      }
    }
  } else if (prior) {
    LOG(WARNING) << he.status().message() << "; starting " << name << " from the rig YAML's prior instead";
    T->q = prior->T_I_X.q;
    sigma->head<3>() = prior->sigma.head<3>();
  } else {
    return he.status();
  }
  if (prior) {
    T->t = prior->T_I_X.t;
    sigma->tail<3>() = prior->sigma.tail<3>();
  }
  return Status::Ok();
}

}  // namespace

int RunCalibrate() {
  const auto wall0 = std::chrono::steady_clock::now();
  // Wall time per stage, for timings.yaml: each lap the time since the last.
  std::vector<std::pair<std::string, double>> stages;
  auto lap_start = wall0;
  auto lap = [&](const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    stages.emplace_back(stage, std::chrono::duration<double>(now - lap_start).count());
    lap_start = now;
  };
  if (Status st = UseRigFilePaths(); !st.ok()) return Fail(st);
  if (FLAGS_bag.empty() || FLAGS_imu.empty() || FLAGS_out.empty()) {
    return Fail(Status::Error("lvicalib calibrate: --bag, --imu and --out are required (and --cam, --target, "
                              "--lidar-topic for the modes that use them)"));
  }
  auto mode = ParseCalibrationMode(FLAGS_mode);
  if (!mode.ok()) return Fail(mode.status());
  const bool compare = FLAGS_compare_individual;
  const bool need_camera = UsesCamera(*mode) || compare;
  const bool need_lidar = UsesLidar(*mode) || compare;
  // An unwritable --out is refused now, not after the calibration.
  if (Status st = PrepareOutputFolder(FLAGS_out,
                                      OutputFolderOptions{FLAGS_force, {"results.yaml", "filter_history.csv", "timings.yaml"}});
      !st.ok()) {
    return Fail(st);
  }
  Inputs in;
  if (Status st = Open(need_camera, need_lidar, &in); !st.ok()) return Fail(st);
  std::optional<GroundTruth> truth;
  if (!FLAGS_ground_truth.empty()) {
    auto gt = LoadGroundTruth(FLAGS_ground_truth);
    if (!gt.ok()) return Fail(gt.status());
    truth = *gt;
  }

  // IMU, still start, gyro-only orientation.
  std::vector<ImuSample> imu;
  {
    StreamRequest req;
    req.imu_topic = in.imu_cfg.rostopic;
    StreamHandlers h;
    h.on_imu = [&](const ImuSample& s) { imu.push_back(s); };
    StreamReport report;
    if (Status st = in.source->Read(req, h, &report); !st.ok()) return Fail(st);
    if (imu.size() < 100) {
      return Fail(Status::Error(FLAGS_bag + " '" + in.imu_cfg.rostopic + "': only " + std::to_string(imu.size()) +
                                " IMU samples"));
    }
  }
  lap("imu_read");
  const ImuGapReport gaps = KeepLongestContinuousStretch(&imu);
  if (gaps.gaps > 0) {
    LOG(WARNING) << FLAGS_bag << " '" << in.imu_cfg.rostopic << "': " << gaps.Describe();
    if (imu.size() < 100) {
      return Fail(Status::Error(FLAGS_bag + " '" + in.imu_cfg.rostopic + "': " + gaps.Describe() +
                                ": only " + std::to_string(imu.size()) + " samples are left"));
    }
  }
  const std::string imu_where = FLAGS_bag + " '" + in.imu_cfg.rostopic + "'";
  StillStartOptions still_options;
  still_options.gyroscope_noise_density = in.imu_cfg.gyroscope_noise_density;
  still_options.accelerometer_noise_density = in.imu_cfg.accelerometer_noise_density;
  auto still = EstimateStillStart(imu, in.rig.gravity_m_s2, still_options);
  if (!still.ok()) return Fail(still.status().WithContext(imu_where));
  if (NsToSeconds(imu.back().t_ns - imu.front().t_ns) - still->duration_s < 1.0) {
    return Fail(Status::Error(imu_where + ": the rig never moves after its " + std::to_string(still->duration_s) +
                              " s still start: nothing to calibrate from (rotate about at least two axes, "
                              "and translate)"));
  }
  auto gyro = IntegrateGyro(imu, still->b_g);
  lap("still_start");
  if (!gyro.ok()) return Fail(gyro.status().WithContext(imu_where));

  CalibrationData data;
  data.imu = &imu;
  data.still = *still;
  data.gyro = &*gyro;
  data.noise = ImuNoise{in.imu_cfg.gyroscope_noise_density, in.imu_cfg.gyroscope_random_walk,
                        in.imu_cfg.accelerometer_noise_density, in.imu_cfg.accelerometer_random_walk};
  // Translations from the rig's priors, else zero with 0.3 m; rotations by hand-eye.
  const Vec6 wide = (Vec6() << Vec3::Constant(2 * kDegToRad), Vec3::Constant(0.3)).finished();
  data.sigma_I_C0 = data.sigma_I_L0 = wide;

  // Camera front-end and R_I_C.
  std::optional<CameraFrontend> fe;
  std::vector<CameraFrame> frames;
  if (need_camera) {
    const CameraConfig& cam = in.camera->camera();
    CameraFrontendOptions o;
    o.max_rate_hz = FLAGS_camera_rate;
    o.cache_dir = DetectionCacheDir();
    auto f = CameraFrontend::Create(cam, in.camera->target, o);
    if (!f.ok()) return Fail(f.status());
    fe.emplace(std::move(f).value());
    CameraFrontendSummary summary;
    auto fr = fe->ProcessRecording(*in.source, in.camera->topic, &summary);
    if (!fr.ok()) return Fail(fr.status());
    lap("camera");
    frames = std::move(fr).value();
    for (const auto& f : frames) {
      if (f.verdict == FrameVerdict::kAccepted) data.frames.push_back(&f);
    }
    std::printf("camera '%s': %s\n", in.camera->topic.c_str(), summary.Describe().c_str());
    if (!frames.empty()) {
      // Frames that cannot meet the IMU stream even at the largest offset
      // searched: a clock problem, named as one (not "no board" or "the rig
      // barely rotates").
      const int64_t reach = SecondsToNs(FLAGS_max_time_offset);
      const int64_t f0 = frames.front().stamp_ns, f1 = frames.back().stamp_ns;
      if (f1 + reach < imu.front().t_ns || f0 - reach > imu.back().t_ns) {
        char span[300];
        std::snprintf(span, sizeof(span),
                      ": its frames (%.3f to %.3f s) and the IMU stream (%.3f to %.3f s) do not overlap, "
                      "even shifted by --max-time-offset %.3f s: the camera and IMU stamps are not on one clock",
                      NsToSeconds(f0), NsToSeconds(f1), NsToSeconds(imu.front().t_ns),
                      NsToSeconds(imu.back().t_ns), FLAGS_max_time_offset);
        return Fail(Status::Error(FLAGS_bag + " '" + in.camera->topic + "'" + span));
      }
    }
    if (data.frames.size() < 20) {
      return Fail(Status::Error(FLAGS_bag + " '" + in.camera->topic + "': only " +
                                std::to_string(data.frames.size()) + " of " + std::to_string(frames.size()) +
                                " frames show the whole board: the camera cannot be calibrated" +
                                (UsesLidar(*mode) ? " (--mode lidar-imu calibrates the LiDAR alone)" : "")));
    }
    // dt_I_C: the camchain's timeshift_cam_imu as the prior, else rate correlation.
    const bool has_shift = cam.has_timeshift;
    if (FLAGS_fixed_time_offsets) {
      data.dt_I_C0 = has_shift ? cam.timeshift_cam_imu_s : 0.0;
      data.sigma_dt_I_C0 = 0;
      std::printf("camera clock offset held at %+.3f ms (--fixed-time-offsets)\n", 1e3 * data.dt_I_C0);
    } else {
      TimeOffsetSearchOptions so;
      so.max_abs_s = FLAGS_max_time_offset;
      auto est = EstimateTimeOffset(CameraRotationIntervals(data.frames), *gyro, so);
      if (!est.ok() && !has_shift) {
        return Fail(est.status().WithContext(FLAGS_bag + " '" + in.camera->topic + "': camera clock offset"));
      }
      if (est.ok()) std::printf("camera clock offset by rate correlation: %s\n", est->Describe().c_str());
      data.sigma_dt_I_C0 = FLAGS_time_offset_sigma;
      if (has_shift) {
        data.dt_I_C0 = cam.timeshift_cam_imu_s;
        data.prior_dt_I_C = cam.timeshift_cam_imu_s;
        std::printf("camera clock offset prior: timeshift_cam_imu %+.3f ms (1-sigma %.3f ms)\n",
                    1e3 * data.dt_I_C0, 1e3 * data.sigma_dt_I_C0);
        if (est.ok() && std::abs(est->dt_s - data.dt_I_C0) > 3 * data.sigma_dt_I_C0) {
          LOG(WARNING) << FLAGS_cam << ": timeshift_cam_imu " << 1e3 * data.dt_I_C0
                       << " ms disagrees with the rate correlation's " << 1e3 * est->dt_s
                       << " ms by more than 3 sigma (" << 3e3 * data.sigma_dt_I_C0
                       << " ms); check the camchain, or remove the key to estimate the offset";
        }
      } else {
        data.dt_I_C0 = est->dt_s;
        data.sigma_dt_I_C0 = std::max(FLAGS_time_offset_sigma, 3 * est->sigma_s);
      }
    }
    auto he = CameraRotationByHandEye(data.frames, *gyro, data.dt_I_C0);
    if (Status st = InitialExtrinsic(he, in.rig.prior_T_I_C, "R_I_C", &data.T_I_C0, &data.sigma_I_C0); !st.ok()) {
      return Fail(st.WithContext(FLAGS_bag));
    }
    if (cam.T_C_I && !in.rig.prior_T_I_C) data.T_I_C0.t = cam.T_C_I->Inverse().t;
    data.camera = &fe->camera();
    data.corners_B.resize(in.camera->target.NumCorners());
    for (int i = 0; i < in.camera->target.NumCorners(); ++i) data.corners_B[i] = in.camera->target.CornerInBoard(i);
    if (in.rig.board_extent_m) {
      const auto& e = *in.rig.board_extent_m;
      data.board_extent = BoardExtent{e[0], e[1], e[2], e[3]};
    } else if (*mode == CalibrationMode::kJoint) {
      LOG(WARNING) << "no board_extent_m in the rig YAML: the camera-LiDAR plane family is off";
    }
  }

  // LiDAR: R_I_L by hand-eye over the first seconds of motion.
  if (need_camera) lap("camera_init");
  std::unique_ptr<SweepStoreSource> sweeps;
  if (need_lidar) {
    SweepStoreOptions store;
    store.max_bytes = static_cast<int64_t>(std::max(0.0, FLAGS_sweep_store_gb) * 1e9);
    auto loaded = SweepStoreSource::Load(in.source, in.lidar_topic, in.rig.lidar_time, store);
    if (!loaded.ok()) return Fail(loaded.status());
    sweeps = std::move(loaded).value();
    LOG(INFO) << FLAGS_bag << " '" << in.lidar_topic << "': " << sweeps->Describe();
    lap("lidar_read");
    data.source = sweeps.get();
    data.lidar_topic = in.lidar_topic;
    data.lidar_time = in.rig.lidar_time;
    data.scan_filter.min_range_m = in.rig.lidar_min_range_m;
    data.scan_filter.max_range_m = in.rig.lidar_max_range_m;
    LidarOdometryOptions lo;
    lo.filter = data.scan_filter;
    lo.end_ns = imu.front().t_ns + SecondsToNs(still->duration_s + FLAGS_init_window);
    if (in.rig.lidar_range_noise_m) lo.matcher.point_noise_m = *in.rig.lidar_range_noise_m;
    TimeOffsetSearchOptions so;
    so.max_abs_s = FLAGS_max_time_offset;
    auto init = InitializeLidarRotation(*sweeps, in.lidar_topic, in.rig.lidar_time, *gyro, lo, so,
                                        FLAGS_fixed_time_offsets ? std::optional<double>(0.0) : std::nullopt);
    StatusOr<HandEyeResult> he = init.ok() ? StatusOr<HandEyeResult>(init->rotation) : init.status();
    if (Status st = InitialExtrinsic(he, in.rig.prior_T_I_L, "R_I_L", &data.T_I_L0, &data.sigma_I_L0); !st.ok()) {
      return Fail(st);
    }
    if (init.ok()) {
      data.lidar_point_noise_m = init->point_noise_m;
      std::printf("LiDAR point noise: %.1f mm (%s), median match residual %.1f mm\n", 1e3 * init->point_noise_m,
                  in.rig.lidar_range_noise_m ? "the rig's lidar.range_noise_m" : "measured on the first sweep",
                  1e3 * init->median_residual_m);
      data.dt_I_L0 = init->offset.dt_s;
      data.sigma_dt_I_L0 =
          init->offset_estimated ? std::max(FLAGS_time_offset_sigma, 3 * init->offset.sigma_s) : 0.0;
      if (init->offset_estimated) {
        std::printf("LiDAR clock offset by rate correlation: %s\n", init->offset.Describe().c_str());
      } else {
        std::printf("LiDAR clock offset held at %+.3f ms (--fixed-time-offsets)\n", 1e3 * data.dt_I_L0);
      }
    } else {
      data.sigma_dt_I_L0 = FLAGS_fixed_time_offsets ? 0.0 : FLAGS_time_offset_sigma;
    }
  }

  // The filter(s).
  FilterRunOptions fo;
  if (FLAGS_plane_noise == "coupled") {
    fo.plane_noise_model = FilterRunOptions::PlaneNoiseModel::kCoupled;
  } else if (FLAGS_plane_noise != "independent") {
    return Fail(Status::Error("--plane-noise: '" + FLAGS_plane_noise + "' is not independent or coupled"));
  }
  ScanPoseReference batch_scan_pose_reference = ScanPoseReference::kFirstScan;
  if (FLAGS_batch_scan_pose_reference == "previous") {
    batch_scan_pose_reference = ScanPoseReference::kPreviousScan;
  } else if (FLAGS_batch_scan_pose_reference != "first") {
    return Fail(Status::Error("--batch-scan-pose-reference: '" + FLAGS_batch_scan_pose_reference +
                              "' is not first or previous"));
  }
  fo.model_odometry_drift = FLAGS_odometry_drift;
  if (FLAGS_pixel_sigma > 0) {
    fo.pixel_sigma = FLAGS_pixel_sigma;
  } else if (!data.frames.empty()) {
    // The corners' noise as the detections show it: their PnP fits leave
    // this much (the pose absorbs 6 of the 2 N residuals, a small share).
    std::vector<double> rms;
    for (const CameraFrame* f : data.frames) rms.push_back(f->board.rms_px);
    std::nth_element(rms.begin(), rms.begin() + rms.size() / 2, rms.end());
    fo.pixel_sigma = std::max(0.05, 1.5 * rms[rms.size() / 2]);
  }
  if (need_camera) std::printf("corner noise: %.3f px (1-sigma)\n", fo.pixel_sigma);
  if (need_lidar) lap("lidar_init");
  auto run = [&](CalibrationMode m) -> StatusOr<FilterSolution> {
    lap("other");
    auto s = RunExtrinsicFilter(data, m, fo);
    lap("filter_" + CalibrationModeName(m));
    if (!s.ok()) return s.status().WithContext(FLAGS_bag);
    std::printf("filter (%s): %d corner, %d scan, %d plane updates, %d gated; %lld of %lld sweeps matched, "
                "%lld board planes; %.1f s\n",
                CalibrationModeName(m).c_str(), s->corner_updates, s->scan_updates, s->plane_updates, s->rejected,
                static_cast<long long>(s->scans_matched), static_cast<long long>(s->scans),
                static_cast<long long>(s->planes_found), s->wall_s);
    for (const auto& w : s->warnings) LOG(WARNING) << CalibrationModeName(m) << ": " << w;
    return s;
  };
  auto main = run(*mode);
  if (!main.ok()) return Fail(main.status());
  CalibrationReport report;
  report.mode = CalibrationModeName(*mode);
  report.truth = truth;
  if (compare) {
    for (CalibrationMode m : {CalibrationMode::kCameraImu, CalibrationMode::kLidarImu}) {
      std::optional<FilterSolution>& slot = m == CalibrationMode::kCameraImu ? report.camera_imu : report.lidar_imu;
      if (m == *mode) {
        slot = *main;
        continue;
      }
      auto s = run(m);
      if (!s.ok()) return Fail(s.status());
      slot = std::move(s).value();
    }
  }
  report.filtered = FromFilter(*mode == CalibrationMode::kJoint ? "joint filtered" : report.mode + " filtered", *main);

  // The batch refinement of every filtered solution.
  if (!FLAGS_no_batch) {
    BatchOptions bo;
    bo.linear_solver = FLAGS_linear_solver.empty() ? in.rig.solver.linear_solver : FLAGS_linear_solver;
    bo.loss = in.rig.solver.loss;
    bo.loss_scale_px = in.rig.solver.loss_scale_px;
    bo.max_iterations = in.rig.solver.max_iterations;
    bo.threads = FLAGS_threads > 0 ? FLAGS_threads : in.rig.solver.threads;
    bo.check_covariance = FLAGS_check_covariance;
    bo.max_outer_iterations = FLAGS_outer_iterations;
    bo.scan_pose_reference = batch_scan_pose_reference;
    if (in.rig.prior_T_I_C) {
      bo.prior_T_I_C = in.rig.prior_T_I_C->T_I_X;
      bo.prior_sigma_I_C = in.rig.prior_T_I_C->sigma;
    }
    if (in.rig.prior_T_I_L) {
      bo.prior_T_I_L = in.rig.prior_T_I_L->T_I_X;
      bo.prior_sigma_I_L = in.rig.prior_T_I_L->sigma;
    }
    auto refine = [&](const FilterSolution& f) -> StatusOr<BatchSolution> {
      lap("other");
      auto b = RefineBatch(data, f.mode, f, fo, bo);
      lap("batch_" + CalibrationModeName(f.mode));
      if (!b.ok()) return b.status().WithContext(FLAGS_bag);
      double solve = 0;
      int its = 0;
      for (const auto& it : b->iterations) {
        solve += it.solve_s;
        its += it.ceres_iterations;
      }
      std::printf("batch (%s): %zu nodes, %d residual blocks, %zu outer iterations, %d Ceres iterations, "
                  "solve %.1f s, covariance %.1f s%s\n",
                  CalibrationModeName(f.mode).c_str(), b->nodes.size(), b->residual_blocks, b->iterations.size(), its,
                  solve, b->covariance_s, b->covariance_ok ? "" : " (rank-deficient)");
      for (const auto& w : b->weak_directions) {
        LOG(WARNING) << CalibrationModeName(f.mode) << " smoothed, weakly observed: " << w;
      }
      return b;
    };
    auto sm = refine(*main);
    if (!sm.ok()) return Fail(sm.status());
    report.smoothed = std::move(sm).value();
    if (compare) {
      for (CalibrationMode m : {CalibrationMode::kCameraImu, CalibrationMode::kLidarImu}) {
        std::optional<BatchSolution>& slot =
            m == CalibrationMode::kCameraImu ? report.smoothed_camera_imu : report.smoothed_lidar_imu;
        if (m == *mode) {
          slot = report.smoothed;
          continue;
        }
        auto b = refine(m == CalibrationMode::kCameraImu ? *report.camera_imu : *report.lidar_imu);
        if (!b.ok()) return Fail(b.status());
        slot = std::move(b).value();
      }
    }
  }

  // Quality: a run whose data disagree with its noise model is not a plain success.
  QualityOptions qo;
  qo.max_gated_share = FLAGS_max_gated_share;
  qo.max_whitened_rms = FLAGS_max_whitened_rms;
  qo.max_filter_smoother_sigmas = FLAGS_max_filter_smoother_sigmas;
  auto add_checks = [&](const std::string& who, const std::vector<std::string>& ws) {
    for (const auto& w : ws) report.quality_warnings.push_back(who + ": " + w);
  };
  add_checks(report.mode, CheckFilterQuality(*main, qo));
  if (report.smoothed) add_checks(report.mode, CheckBatchQuality(*report.smoothed, *main, qo));
  if (compare) {
    for (const auto* pair : {&report.camera_imu, &report.lidar_imu}) {
      if (!*pair || (*pair)->mode == *mode) continue;
      add_checks(CalibrationModeName((*pair)->mode), CheckFilterQuality(**pair, qo));
    }
    if (report.smoothed_camera_imu && *mode != CalibrationMode::kCameraImu) {
      add_checks("camera-imu", CheckBatchQuality(*report.smoothed_camera_imu, *report.camera_imu, qo));
    }
    if (report.smoothed_lidar_imu && *mode != CalibrationMode::kLidarImu) {
      add_checks("lidar-imu", CheckBatchQuality(*report.smoothed_lidar_imu, *report.lidar_imu, qo));
    }
  }
  if (Status st = WriteResultsYaml(FLAGS_out + "/results.yaml", report); !st.ok()) return Fail(st);
  if (Status st = WriteFilterHistoryCsv(FLAGS_out + "/filter_history.csv", *main); !st.ok()) return Fail(st);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  lap("other");
  // Stages that ran more than once (the "other" between them) summed.
  std::vector<std::pair<std::string, double>> summed;
  for (const auto& [name, t] : stages) {
    auto it = std::find_if(summed.begin(), summed.end(), [&](const auto& e) { return e.first == name; });
    if (it == summed.end()) {
      summed.emplace_back(name, t);
    } else {
      it->second += t;
    }
  }
  if (Status st = WriteTimingsYaml(FLAGS_out + "/timings.yaml", report, wall, summed); !st.ok()) return Fail(st);
  std::printf("%s", FormatCalibrationTable(report).c_str());
  std::printf("\nWrote %s/results.yaml, filter_history.csv and timings.yaml (%.1f s)\n", FLAGS_out.c_str(), wall);
  if (!report.quality_warnings.empty()) {
    std::printf("\nSUSPECT: the result is written but failed %zu quality check(s); do not use it as is:\n",
                report.quality_warnings.size());
    for (const auto& w : report.quality_warnings) std::printf("  - %s\n", w.c_str());
    return kExitSuspect;
  }
  return 0;
}

}  // namespace lvicalib::cli
