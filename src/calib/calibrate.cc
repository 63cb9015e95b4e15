#include "lvicalib/calib/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <future>
#include <memory>

#include "lvicalib/calib/estimation_settings.h"
#include "lvicalib/calib/extrinsic_init.h"
#include "lvicalib/calib/imu_gaps.h"
#include "lvicalib/calib/time_offset_init.h"
#include "lvicalib/frontend/board_order.h"
#include "lvicalib/frontend/camera_frontend.h"
#include "lvicalib/imu_integration.h"
#include "lvicalib/io/sweep_store.h"
#include "lvicalib/logging.h"
#include "lvicalib/units.h"

namespace lvicalib {
namespace {

// Fewer IMU samples than this (after the longest continuous stretch is
// kept): not a recording to calibrate from. 100 samples are a quarter of a
// second at 400 Hz, less than any still start.
constexpr size_t kMinImuSamples = 100;

// Says one line through CalibrationOptions::on_note, and keeps it for the
// report (CalibrationEvidence::notes).
class Notes {
 public:
  Notes(const std::function<void(const std::string&)>& sink, std::vector<std::string>* kept)
      : sink_(sink), kept_(kept) {}
  void operator()(const char* fmt, ...) const __attribute__((format(printf, 2, 3))) {
    va_list args;
    va_start(args, fmt);
    char buf[1024];
    std::vsnprintf(buf, sizeof(buf), fmt, args);
    va_end(args);
    kept_->push_back(buf);
    if (sink_) sink_(buf);
  }

 private:
  const std::function<void(const std::string&)>& sink_;
  std::vector<std::string>* kept_;
};

// Wall time per stage: each lap the time since the last, a stage that
// recurs summed.
class StageClock {
 public:
  StageClock() : start_(std::chrono::steady_clock::now()), lap_(start_) {}
  void Lap(const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    const double t = std::chrono::duration<double>(now - lap_).count();
    lap_ = now;
    auto it = std::find_if(stages_.begin(), stages_.end(), [&](const auto& e) { return e.first == stage; });
    if (it == stages_.end()) {
      stages_.emplace_back(stage, t);
    } else {
      it->second += t;
    }
  }
  double Total() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  const std::vector<std::pair<std::string, double>>& stages() const { return stages_; }

 private:
  std::chrono::steady_clock::time_point start_, lap_;
  std::vector<std::pair<std::string, double>> stages_;
};

// The rotation by hand-eye (or, when the motion cannot give it, the rig's
// prior, with a warning); the translation from the prior, else zero.
Status InitialExtrinsic(const StatusOr<HandEyeResult>& he, const std::optional<ExtrinsicPrior>& prior,
                        const char* name, const std::string& rig_path, const CalibrationOptions& o,
                        const Notes& note, Pose* T, Vec6* sigma) {
  *T = Pose();
  if (he.ok()) {
    note("hand-eye %s: %d pairs, residual %.3f deg", name, he->pairs, he->rms_deg);
    T->q = he->q_I_X;
    if (prior) {
      // A prior the data contradict: prior_agreement_sigmas of the prior's
      // rotation and of the hand-eye's per-pair residual (a bound on its own
      // error) together. Starting from either would end confidently wrong
      // (the outside probe: a prior 100 deg off with a tight sigma gave
      // T_I_L 110 deg off).
      const double angle_deg = AngleBetween(he->q_I_X, prior->T_I_X.q) * kDegPerRad;
      const double sigma_deg = std::hypot(prior->sigma.head<3>().norm() * kDegPerRad, he->rms_deg);
      if (angle_deg > o.prior_agreement_sigmas * sigma_deg) {
        char why[400];
        std::snprintf(why, sizeof(why),
                      "%s: the rig YAML's prior %s is %.2f deg from the hand-eye rotation of the data (%d pairs, "
                      "residual %.3f deg), more than %g sigma (%.2f deg): the prior is wrong (frames, units, or "
                      "its direction: T_I_X maps X into I) or its sigma is too tight",
                      rig_path.c_str(), name, angle_deg, he->pairs, he->rms_deg, o.prior_agreement_sigmas,
                      o.prior_agreement_sigmas * sigma_deg);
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

Status CheckInputs(const CalibrationInputs& in, bool need_camera, bool need_lidar) {
  if (in.source == nullptr) return Status::Error("Calibrate: CalibrationInputs::source is not set");
  if (need_camera && (in.camera == nullptr || in.target == nullptr || in.camera_topic.empty())) {
    return Status::Error("the camera modes need the camchain, the target and the camera topic");
  }
  if (need_lidar && in.lidar_topic.empty()) {
    return Status::Error("the LiDAR modes need the LiDAR topic (--lidar-topic, or lidar.topic in the rig YAML)");
  }
  return Status::Ok();
}

}  // namespace

StatusOr<CalibrationResult> Calibrate(const CalibrationInputs& in, const CalibrationOptions& o) {
  StageClock clock;
  CalibrationResult result;
  const Notes note(o.on_note, &result.evidence.notes);
  const CalibrationMode mode = o.mode;
  const bool compare = o.compare_individual;
  const bool need_camera = UsesCamera(mode) || compare;
  const bool need_lidar = UsesLidar(mode) || compare;
  LVICALIB_RETURN_IF_ERROR(CheckInputs(in, need_camera, need_lidar));
  const std::string& bag = in.source->path();

  // The LiDAR topic decoded once (io/sweep_store.h). With background_lidar_read
  // a second reader of the recording does it while the IMU and the images
  // are read and detected (no gain measured on the simulated suites, whose
  // images are cheap to decode; meant for costly ones); its result is taken
  // where the foreground read would have run, so errors and the output do
  // not depend on which finished first.
  SweepStoreOptions store;
  store.max_bytes = std::max<int64_t>(0, o.sweep_store_bytes);
  store.progress = o.progress;
  std::unique_ptr<SensorSource> lidar_reader;
  std::future<StatusOr<std::unique_ptr<SweepStoreSource>>> lidar_loading;
  if (need_lidar && o.background_lidar_read) {
    auto second = OpenRecording(bag);
    if (second.ok()) {
      lidar_reader = std::move(second).value();
      SweepStoreOptions background = store;
      background.progress = false;  // the camera's progress has the terminal
      lidar_loading = std::async(std::launch::async, [&in, background, reader = lidar_reader.get()] {
        return SweepStoreSource::Load(reader, in.lidar_topic, in.rig.lidar_time, background);
      });
    } else {
      LOG(WARNING) << "a second reader of " << bag << " could not be opened (" << second.status().message()
                   << "); the LiDAR is read after the camera";
    }
  }

  // IMU, still start, gyro-only orientation.
  std::vector<ImuSample> imu;
  const std::string imu_where = bag + " '" + in.imu.rostopic + "'";
  {
    StreamRequest req;
    req.imu_topic = in.imu.rostopic;
    StreamHandlers h;
    h.on_imu = [&](const ImuSample& s) { imu.push_back(s); };
    StreamReport report;
    LVICALIB_RETURN_IF_ERROR(in.source->Read(req, h, &report));
    if (const TopicReadStats* t = report.Find(in.imu.rostopic)) result.report.sensors.imu_frame_id = t->frame_id;
    if (imu.size() < kMinImuSamples) {
      return Status::Error(imu_where + ": only " + std::to_string(imu.size()) + " IMU samples");
    }
  }
  clock.Lap("imu_read");
  const ImuGapReport gaps = KeepLongestContinuousStretch(&imu);
  if (gaps.gaps > 0) {
    LOG(WARNING) << imu_where << ": " << gaps.Describe();
    if (imu.size() < kMinImuSamples) {
      return Status::Error(imu_where + ": " + gaps.Describe() + ": only " + std::to_string(imu.size()) +
                           " samples are left");
    }
  }
  StillStartOptions still_options = o.still;
  still_options.gyroscope_noise_density = in.imu.gyroscope_noise_density;
  still_options.accelerometer_noise_density = in.imu.accelerometer_noise_density;
  auto still = EstimateStillStart(imu, in.rig.gravity_m_s2, still_options);
  if (!still.ok()) return still.status().WithContext(imu_where);
  if (NsToSeconds(imu.back().t_ns - imu.front().t_ns) - still->duration_s < 1.0) {
    return Status::Error(imu_where + ": the rig never moves after its " + std::to_string(still->duration_s) +
                         " s still start: nothing to calibrate from (rotate about at least two axes, and "
                         "translate)");
  }
  result.report.still_duration_s = still->duration_s;
  result.report.still_gyro_mean_radps = still->b_g;
  auto gyro = IntegrateGyro(imu, still->b_g);
  clock.Lap("still_start");
  if (!gyro.ok()) return gyro.status().WithContext(imu_where);

  // The clock-offset search by rate correlation, for the camera and the LiDAR.
  TimeOffsetSearchOptions search;
  search.max_abs_s = o.max_time_offset_s;
  search.step_s = o.time_offset_step_s;

  CalibrationData data;
  data.imu = &imu;
  data.still = *still;
  data.gyro = &*gyro;
  data.noise = ImuNoise{in.imu.gyroscope_noise_density, in.imu.gyroscope_random_walk,
                        in.imu.accelerometer_noise_density, in.imu.accelerometer_random_walk};
  // Translations from the rig's priors, else zero; rotations by hand-eye.
  const Vec6 wide = (Vec6() << Vec3::Constant(o.initial_rotation_sigma_deg * kRadPerDeg),
                     Vec3::Constant(o.initial_translation_sigma_m))
                        .finished();
  data.sigma_I_C0 = data.sigma_I_L0 = wide;

  // Camera front-end, dt_I_C and R_I_C.
  std::optional<CameraFrontend> fe;
  std::vector<CameraFrame> frames;
  if (need_camera) {
    const CameraConfig& cam = *in.camera;
    const std::string cam_where = bag + " '" + in.camera_topic + "'";
    CameraFrontendOptions fo;
    fo.max_rate_hz = o.camera_rate_hz;
    fo.cache_dir = o.detection_cache_dir;
    auto f = CameraFrontend::Create(cam, *in.target, fo);
    if (!f.ok()) return f.status();
    fe.emplace(std::move(f).value());
    CameraFrontendSummary summary;
    auto fr = fe->ProcessRecording(*in.source, in.camera_topic, &summary);
    if (!fr.ok()) return fr.status();
    result.report.sensors.camera_frame_id = summary.frame_id;
    clock.Lap("camera");
    frames = std::move(fr).value();
    if (!in.target->IsAprilGrid() && !BoardOrderIsUnambiguous(*in.target, nullptr)) {
      // The IMU's turn between two frames, for the board's 180-degree turn
      // (board_order.h). Its sigma: the gyro's white noise over the interval,
      // and the camera's unknown clock offset (up to --max-time-offset): the
      // turn over the shifted interval lies within w_max dt of it, w_max the
      // fastest rate measured around the interval.
      const int64_t reach = SecondsToNs(o.max_time_offset_s);
      ImuAngleFn angle = [&](int64_t t0, int64_t t1) -> std::optional<ImuAngle> {
        if (!gyro->Covers(t0) || !gyro->Covers(t1)) return std::nullopt;
        const auto by_time = [](const ImuSample& a, int64_t t) { return a.t_ns < t; };
        auto it = std::lower_bound(imu.begin(), imu.end(), t0 - reach, by_time);
        double w_max = 0.0;
        for (; it != imu.end() && it->t_ns <= t1 + reach; ++it) w_max = std::max(w_max, (it->omega_I - still->b_g).norm());
        const double dt = NsToSeconds(t1 - t0);
        ImuAngle a;
        a.angle_rad = AngleBetween(gyro->At(t0).q, gyro->At(t1).q);
        a.sigma_rad = in.imu.gyroscope_noise_density * std::sqrt(dt) + w_max * dt;
        return a;
      };
      const BoardOrderSummary order = ResolveBoardOrder(*in.target, angle, BoardOrderOptions{}, &frames);
      note("camera '%s': %s", in.camera_topic.c_str(), order.Describe().c_str());
    }
    for (const auto& f : frames) {
      if (f.verdict == FrameVerdict::kAccepted) data.frames.push_back(&f);
    }
    note("camera '%s': %s", in.camera_topic.c_str(), summary.Describe().c_str());
    if (!frames.empty()) {
      // Frames that cannot meet the IMU stream even at the largest offset
      // searched: a clock problem, named as one (not "no board" or "the rig
      // barely rotates").
      const int64_t reach = SecondsToNs(o.max_time_offset_s);
      const int64_t f0 = frames.front().stamp_ns, f1 = frames.back().stamp_ns;
      if (f1 + reach < imu.front().t_ns || f0 - reach > imu.back().t_ns) {
        char span[300];
        std::snprintf(span, sizeof(span),
                      ": its frames (%.3f to %.3f s) and the IMU stream (%.3f to %.3f s) do not overlap, "
                      "even shifted by --max-time-offset %.3f s: the camera and IMU stamps are not on one clock",
                      NsToSeconds(f0), NsToSeconds(f1), NsToSeconds(imu.front().t_ns),
                      NsToSeconds(imu.back().t_ns), o.max_time_offset_s);
        return Status::Error(cam_where + span);
      }
    }
    if (static_cast<int>(data.frames.size()) < o.min_accepted_frames) {
      return Status::Error(cam_where + ": only " + std::to_string(data.frames.size()) + " of " +
                           std::to_string(frames.size()) +
                           " frames show the board: the camera cannot be calibrated" +
                           (UsesLidar(mode) ? " (--mode lidar-imu calibrates the LiDAR alone)" : ""));
    }
    // dt_I_C: the camchain's timeshift_cam_imu as the prior, else rate correlation.
    const bool has_shift = cam.has_timeshift;
    if (o.fixed_time_offsets) {
      data.dt_I_C0 = has_shift ? cam.timeshift_cam_imu_s : 0.0;
      data.sigma_dt_I_C0 = 0;
      note("camera clock offset held at %+.3f ms (--fixed-time-offsets)", 1e3 * data.dt_I_C0);
    } else {
      auto est = EstimateTimeOffset(CameraRotationIntervals(data.frames), *gyro, search);
      if (!est.ok() && !has_shift) return est.status().WithContext(cam_where + ": camera clock offset");
      if (est.ok()) note("camera clock offset by rate correlation: %s", est->Describe().c_str());
      data.sigma_dt_I_C0 = o.time_offset_sigma_s;
      if (has_shift) {
        data.dt_I_C0 = cam.timeshift_cam_imu_s;
        data.prior_dt_I_C = cam.timeshift_cam_imu_s;
        note("camera clock offset prior: timeshift_cam_imu %+.3f ms (1-sigma %.3f ms)", 1e3 * data.dt_I_C0,
             1e3 * data.sigma_dt_I_C0);
        if (est.ok() && std::abs(est->dt_s - data.dt_I_C0) > 3 * data.sigma_dt_I_C0) {
          LOG(WARNING) << in.camchain_path << ": timeshift_cam_imu " << 1e3 * data.dt_I_C0
                       << " ms disagrees with the rate correlation's " << 1e3 * est->dt_s
                       << " ms by more than 3 sigma (" << 3e3 * data.sigma_dt_I_C0
                       << " ms); check the camchain, or remove the key to estimate the offset";
        }
      } else {
        data.dt_I_C0 = est->dt_s;
        data.sigma_dt_I_C0 = std::max(o.time_offset_sigma_s, 3 * est->sigma_s);
      }
    }
    auto he = CameraRotationByHandEye(data.frames, *gyro, data.dt_I_C0, o.hand_eye);
    if (Status st = InitialExtrinsic(he, in.rig.prior_T_I_C, "R_I_C", in.rig.path, o, note, &data.T_I_C0,
                                     &data.sigma_I_C0);
        !st.ok()) {
      return st.WithContext(bag);
    }
    if (cam.T_C_I && !in.rig.prior_T_I_C) data.T_I_C0.t = cam.T_C_I->Inverse().t;
    data.camera = &fe->camera();
    data.corners_B.resize(in.target->NumCorners());
    for (int i = 0; i < in.target->NumCorners(); ++i) data.corners_B[i] = in.target->CornerInBoard(i);
    if (in.rig.board_extent_m) {
      const auto& e = *in.rig.board_extent_m;
      data.board_extent = BoardExtent{e[0], e[1], e[2], e[3]};
    } else if (in.target->IsAprilGrid()) {
      // An AprilGrid's print ends at its corner squares: without a measured
      // border, the board is at least that.
      const auto e = in.target->PatternExtent();
      data.board_extent = BoardExtent{e[0], e[1], e[2], e[3]};
      if (mode == CalibrationMode::kJoint) {
        LOG(WARNING) << "no board_extent_m in the rig YAML: the camera-LiDAR planes use the AprilGrid's own "
                        "area, x in [" << e[0] << ", " << e[1] << "] m, y in [" << e[2] << ", " << e[3]
                     << "] m of the target frame (a white border around it is not counted)";
      }
    } else if (mode == CalibrationMode::kJoint) {
      LOG(WARNING) << "no board_extent_m in the rig YAML: the camera-LiDAR plane family is off";
    }
    clock.Lap("camera_init");
  }

  // LiDAR: the sweeps decoded once, R_I_L by hand-eye over the first seconds
  // of motion, dt_I_L, the point noise.
  std::unique_ptr<SweepStoreSource> sweeps;
  if (need_lidar) {
    auto loaded = lidar_loading.valid() ? lidar_loading.get()
                                        : SweepStoreSource::Load(in.source, in.lidar_topic, in.rig.lidar_time, store);
    if (!loaded.ok()) return loaded.status();
    sweeps = std::move(loaded).value();
    result.report.sensors.lidar_frame_id = sweeps->frame_id();
    LOG(INFO) << bag << " '" << in.lidar_topic << "': " << sweeps->Describe();
    clock.Lap("lidar_read");
    data.source = sweeps.get();
    data.lidar_topic = in.lidar_topic;
    data.lidar_time = in.rig.lidar_time;
    data.scan_filter.min_range_m = in.rig.lidar_min_range_m;
    data.scan_filter.max_range_m = in.rig.lidar_max_range_m;
    data.scan_filter.threads = o.matcher.threads;
    data.matcher = o.matcher;
    LidarOdometryOptions lo;
    lo.filter = data.scan_filter;
    lo.matcher = o.matcher;
    lo.end_ns = imu.front().t_ns + SecondsToNs(still->duration_s + o.init_window_s);
    if (in.rig.lidar_range_noise_m) lo.matcher.point_noise_m = *in.rig.lidar_range_noise_m;
    auto init = InitializeLidarRotation(*sweeps, in.lidar_topic, in.rig.lidar_time, *gyro, lo, search,
                                        o.fixed_time_offsets ? std::optional<double>(0.0) : std::nullopt,
                                        o.hand_eye);
    StatusOr<HandEyeResult> he = init.ok() ? StatusOr<HandEyeResult>(init->rotation) : init.status();
    LVICALIB_RETURN_IF_ERROR(
        InitialExtrinsic(he, in.rig.prior_T_I_L, "R_I_L", in.rig.path, o, note, &data.T_I_L0, &data.sigma_I_L0));
    if (init.ok()) {
      data.lidar_point_noise_m = init->point_noise_m;
      note("LiDAR point noise: %.1f mm (%s), median match residual %.1f mm", 1e3 * init->point_noise_m,
           in.rig.lidar_range_noise_m ? "the rig's lidar.range_noise_m" : "measured on the first sweep",
           1e3 * init->median_residual_m);
      data.dt_I_L0 = init->offset.dt_s;
      data.sigma_dt_I_L0 = init->offset_estimated ? std::max(o.time_offset_sigma_s, 3 * init->offset.sigma_s) : 0.0;
      if (init->offset_estimated) {
        note("LiDAR clock offset by rate correlation: %s", init->offset.Describe().c_str());
      } else {
        note("LiDAR clock offset held at %+.3f ms (--fixed-time-offsets)", 1e3 * data.dt_I_L0);
      }
    } else {
      data.sigma_dt_I_L0 = o.fixed_time_offsets ? 0.0 : o.time_offset_sigma_s;
    }
  }

  // The corner noise.
  FilterRunOptions fo = o.filter;
  fo.progress = o.progress;
  if (o.pixel_sigma_px > 0) {
    fo.measurement.pixel_sigma = o.pixel_sigma_px;
  } else if (!data.frames.empty()) {
    std::vector<double> rms;
    for (const CameraFrame* f : data.frames) rms.push_back(f->board.rms_px);
    std::nth_element(rms.begin(), rms.begin() + rms.size() / 2, rms.end());
    fo.measurement.pixel_sigma = std::max(o.min_pixel_sigma_px, o.pixel_sigma_pnp_factor * rms[rms.size() / 2]);
  }
  if (need_camera) note("corner noise: %.3f px (1-sigma)", fo.measurement.pixel_sigma);
  if (need_lidar) clock.Lap("lidar_init");

  // The filter(s).
  auto run = [&](CalibrationMode m) -> StatusOr<FilterSolution> {
    clock.Lap("other");
    auto s = RunExtrinsicFilter(data, m, fo);
    clock.Lap("filter_" + CalibrationModeName(m));
    if (!s.ok()) return s.status().WithContext(bag);
    note("filter (%s): %d corner, %d scan, %d plane updates, %d gated; %lld of %lld sweeps matched, %lld board "
         "planes (%lld sweeps not searched before the board's place was known to the search margin); %.1f s",
         CalibrationModeName(m).c_str(), s->corner_updates, s->scan_updates, s->plane_updates, s->rejected,
         static_cast<long long>(s->scans_matched), static_cast<long long>(s->scans),
         static_cast<long long>(s->planes_found), static_cast<long long>(s->planes_not_searched), s->wall_s);
    for (const auto& w : s->warnings) LOG(WARNING) << CalibrationModeName(m) << ": " << w;
    return s;
  };
  auto main = run(mode);
  if (!main.ok()) return main.status();
  CalibrationReport& report = result.report;
  report.mode = CalibrationModeName(mode);
  report.estimation_settings_yaml = FormatEstimationSettingsYaml(ListEstimationSettings(o), 2);
  report.truth = in.truth;
  report.sensors.imu_topic = in.imu.rostopic;
  if (need_camera && in.camera != nullptr) {
    report.sensors.camera_topic = in.camera->rostopic;
    report.camera = *in.camera;
  }
  if (need_lidar) report.sensors.lidar_topic = in.lidar_topic;
  if (compare) {
    for (CalibrationMode m : {CalibrationMode::kCameraImu, CalibrationMode::kLidarImu}) {
      std::optional<FilterSolution>& slot = m == CalibrationMode::kCameraImu ? report.camera_imu : report.lidar_imu;
      if (m == mode) {
        slot = *main;
        continue;
      }
      auto s = run(m);
      if (!s.ok()) return s.status();
      slot = std::move(s).value();
    }
  }
  report.filtered = FromFilter(mode == CalibrationMode::kJoint ? "joint filtered" : report.mode + " filtered", *main);

  // The batch refinement of every filtered solution.
  if (o.batch) {
    BatchOptions bo = o.batch_options;
    bo.progress = o.progress;
    auto refine = [&](const FilterSolution& f) -> StatusOr<BatchSolution> {
      clock.Lap("other");
      auto b = RefineBatch(data, f.mode, f, fo.measurement, bo, in.truth ? &*in.truth : nullptr);
      clock.Lap("batch_" + CalibrationModeName(f.mode));
      if (!b.ok()) return b.status().WithContext(bag);
      double solve = 0;
      int its = 0;
      for (const auto& it : b->iterations) {
        solve += it.solve_s;
        its += it.ceres_iterations;
      }
      note("batch (%s): %zu nodes, %d residual blocks, %zu outer iterations, %d Ceres iterations, solve %.1f s, "
           "covariance %.1f s%s",
           CalibrationModeName(f.mode).c_str(), b->nodes.size(), b->residual_blocks, b->iterations.size(), its,
           solve, b->covariance_s, b->covariance_ok ? "" : " (rank-deficient)");
      for (const auto& w : b->weak_directions) {
        LOG(WARNING) << CalibrationModeName(f.mode) << " smoothed, weakly observed: " << w;
      }
      return b;
    };
    auto sm = refine(*main);
    if (!sm.ok()) return sm.status();
    report.smoothed = std::move(sm).value();
    if (compare) {
      for (CalibrationMode m : {CalibrationMode::kCameraImu, CalibrationMode::kLidarImu}) {
        std::optional<BatchSolution>& slot =
            m == CalibrationMode::kCameraImu ? report.smoothed_camera_imu : report.smoothed_lidar_imu;
        if (m == mode) {
          slot = report.smoothed;
          continue;
        }
        auto b = refine(m == CalibrationMode::kCameraImu ? *report.camera_imu : *report.lidar_imu);
        if (!b.ok()) return b.status();
        slot = std::move(b).value();
      }
    }
  }

  // Quality: a run whose data disagree with its noise model is not a plain success.
  const QualityOptions& qo = o.quality;
  auto add_checks = [&](const std::string& who, const std::vector<std::string>& ws) {
    for (const auto& w : ws) report.quality_warnings.push_back(who + ": " + w);
  };
  add_checks(report.mode, CheckFilterQuality(*main, qo));
  if (report.smoothed) add_checks(report.mode, CheckBatchQuality(*report.smoothed, *main, qo));
  if (compare) {
    for (const auto* pair : {&report.camera_imu, &report.lidar_imu}) {
      if (!*pair || (*pair)->mode == mode) continue;
      add_checks(CalibrationModeName((*pair)->mode), CheckFilterQuality(**pair, qo));
    }
    if (report.smoothed_camera_imu && mode != CalibrationMode::kCameraImu) {
      add_checks("camera-imu", CheckBatchQuality(*report.smoothed_camera_imu, *report.camera_imu, qo));
    }
    if (report.smoothed_lidar_imu && mode != CalibrationMode::kLidarImu) {
      add_checks("lidar-imu", CheckBatchQuality(*report.smoothed_lidar_imu, *report.lidar_imu, qo));
    }
  }
  result.filter = std::move(main).value();
  clock.Lap("other");
  result.stages_s = clock.stages();
  result.wall_s = clock.Total();
  // What the report draws besides the solutions.
  CalibrationEvidence& ev = result.evidence;
  ev.imu = imu;
  for (const CameraFrame* f : data.frames) ev.accepted_frames.push_back(*f);
  ev.board_extent = data.board_extent;
  ev.lidar_point_noise_m = data.lidar_point_noise_m;
  ev.pixel_sigma_px = fo.measurement.pixel_sigma;
  return result;
}

}  // namespace lvicalib
