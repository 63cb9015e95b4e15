#include "lvicalib/calib/extrinsic_filter_run.h"

#include <algorithm>
#include <cstdio>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <optional>

#include <Eigen/Dense>

#include "lvicalib/ekf/innovation_scale.h"
#include "lvicalib/imu_integration.h"
#include "lvicalib/logging.h"
#include "lvicalib/progress.h"

namespace lvicalib {

std::string CalibrationModeName(CalibrationMode m) {
  switch (m) {
    case CalibrationMode::kJoint: return "joint";
    case CalibrationMode::kCameraImu: return "camera-imu";
    case CalibrationMode::kLidarImu: return "lidar-imu";
  }
  return "?";
}

StatusOr<CalibrationMode> ParseCalibrationMode(const std::string& name) {
  for (auto m : {CalibrationMode::kJoint, CalibrationMode::kCameraImu, CalibrationMode::kLidarImu}) {
    if (CalibrationModeName(m) == name) return m;
  }
  return Status::Error("--mode should be joint, camera-imu or lidar-imu, but is '" + name + "'");
}

namespace {

constexpr double kDeg = M_PI / 180.0;

Vec6 RpyXyz(const Pose& T) {
  Vec6 v;
  v << RpyFromRotation(T.R()) / kDeg, T.t;
  return v;
}

Vec6 ThreeSigma(const Mat6& P) {
  Vec6 s = 3.0 * P.diagonal().cwiseMax(0.0).cwiseSqrt();
  s.head<3>() /= kDeg;
  return s;
}

}  // namespace

Status CalibrationData::ForEachSweep(const std::string& stage, bool progress_on,
                                     const std::function<void(LidarScan&&)>& on_scan) const {
  const std::vector<TopicInfo> topics = source->Topics();  // by value: keep it alive
  const TopicInfo* topic = FindTopic(topics, lidar_topic);
  Progress progress(stage, topic ? topic->message_count : 0, progress_on && Progress::DefaultEnabled());
  int64_t seen = 0;
  StreamRequest req;
  req.lidar_topic = lidar_topic;
  req.lidar_time = lidar_time;
  StreamHandlers h;
  h.on_scan = [&](LidarScan&& scan) {
    progress.Update(++seen);
    on_scan(std::move(scan));
  };
  const Status st = source->Read(req, h, nullptr);
  progress.Finish();
  return st;
}

PlaneCovariance CameraPlaneNoise(const CameraFrame& f, const BoardExtent* e, const FilterRunOptions& o) {
  const Vec3 centre_B =
      e ? Vec3(0.5 * (e->x_min + e->x_max), 0.5 * (e->y_min + e->y_max), 0.0) : Vec3::Zero();
  if (o.plane_noise_model == FilterRunOptions::PlaneNoiseModel::kCoupled) {
    return BoardPlaneCovarianceInCamera(f.board.T_C_B, f.board.covariance) +
           IsotropicPlaneCovariance(f.n_C, f.board.T_C_B * centre_B, o.camera_plane_angle_deg * kDeg,
                                    o.camera_plane_distance_m);
  }
  const Mat6& C = f.board.covariance;
  const Mat3 R = f.board.T_C_B.R();
  const double var_a = std::max({(R.col(0).transpose() * C.block<3, 3>(0, 0) * R.col(0))(0),
                                 (R.col(1).transpose() * C.block<3, 3>(0, 0) * R.col(1))(0), 0.0});
  const double var_d = std::max(0.0, (f.n_C.transpose() * C.block<3, 3>(3, 3) * f.n_C)(0));
  // About the foot of the perpendicular: no tilt-distance correlation.
  return IsotropicPlaneCovariance(f.n_C, -f.d_C * f.n_C, std::max(o.camera_plane_angle_deg * kDeg, std::sqrt(var_a)),
                                  std::max(o.camera_plane_distance_m, std::sqrt(var_d)));
}

bool FindSweepBoardPlane(const CalibrationData& d, const FilterRunOptions& o, const LidarScan& scan,
                         const Pose& T_W_Ik, const Pose& T_I_L, int64_t dt_I_C_ns, PlanePairObservation* out) {
  if (!d.board_extent ||
      NearestFrame(d.frames, scan.stamp_ns - dt_I_C_ns, SecondsToNs(o.plane_image_window_s)) == nullptr) {
    return false;
  }
  const Pose T_Lk_B = T_I_L.Inverse() * T_W_Ik.Inverse();
  BoardPlaneOptions bo;
  bo.point_noise_m = d.lidar_point_noise_m;
  auto plane = ExtractBoardPlane(ScanPointsL(scan), PredictBoard(T_Lk_B, Pose(), *d.board_extent), bo);
  if (!plane.ok()) return false;
  out->plane_L = {plane->n_L, plane->d_L};
  out->covariance_L = LidarPlaneNoise(*plane, *d.board_extent, o);
  return true;
}

PlaneCovariance LidarPlaneNoise(const LidarBoardPlane& plane, const BoardExtent& e, const FilterRunOptions& o) {
  if (o.plane_noise_model == FilterRunOptions::PlaneNoiseModel::kCoupled) {
    return plane.covariance + IsotropicPlaneCovariance(plane.n_L, plane.centroid_L, o.lidar_plane_angle_deg * kDeg,
                                                       o.lidar_plane_distance_m);
  }
  const double n = static_cast<double>(std::max<size_t>(1, plane.inliers.size()));
  const double half = 0.25 * (e.width() + e.height());
  return IsotropicPlaneCovariance(plane.n_L, -plane.d_L * plane.n_L,
                                  std::max(o.lidar_plane_angle_deg * kDeg, plane.rms_m / (half * std::sqrt(n))),
                                  std::max(o.lidar_plane_distance_m, plane.rms_m / std::sqrt(n)));
}

Mat6 ScanCovariance(const Mat6& information, const FilterRunOptions& o) {
  Mat6 info = information;
  info.diagonal().array() += 1e-6;
  Mat6 cov = o.scan_covariance_scale * info.inverse();
  cov.diagonal().head<3>().array() += std::pow(o.scan_rotation_floor_deg * kDeg, 2);
  cov.diagonal().tail<3>().array() += std::pow(o.scan_translation_floor_m, 2);
  return 0.5 * (cov + cov.transpose());
}

namespace {

// Drives the EKF through the recording in time order.
class FilterDriver {
 public:
  FilterDriver(const CalibrationData& d, CalibrationMode mode, const FilterRunOptions& o, ExtrinsicEkf* ekf,
               size_t k, const ImuSample& start)
      : d_(d), mode_(mode), o_(o), ekf_(*ekf), imu_(*d.imu), k_(k), last_(start), t0_(start.t_ns) {
    recent_.push_back({start.t_ns, ekf_.imu().nav.T_W_I});
    scan_noise = InnovationScale(6, o.scan_noise_block);
    while (next_frame_ < d_.frames.size() && FrameTime(*d_.frames[next_frame_]) <= t0_) ++next_frame_;
  }

  // Offsets in use, ns: an image stamped t_C is processed at t_C + dt_I_C.
  int64_t DtC() const { return SecondsToNs(ekf_.dt_I_C()); }
  int64_t DtL() const { return SecondsToNs(ekf_.dt_I_L()); }
  int64_t FrameTime(const CameraFrame& f) const { return f.stamp_ns + DtC(); }

  int64_t end_ns() const { return imu_.back().t_ns; }

  /// Processes every image up to t_ns, then propagates to t_ns.
  void AdvanceTo(int64_t t_ns) {
    while (next_frame_ < d_.frames.size() && FrameTime(*d_.frames[next_frame_]) <= t_ns) {
      const CameraFrame& f = *d_.frames[next_frame_++];
      const int64_t t_f = FrameTime(f);
      if (t_f <= last_.t_ns) continue;  // the offset moved it behind the filter's time
      PropagateTo(t_f);
      HandleFrame(f);
    }
    PropagateTo(t_ns);
  }

  /// Deskews, matches and (joint mode) searches the board plane of one sweep.
  void HandleScan(LidarScan&& scan, std::optional<ScanToMapMatcher>* matcher, FilterSolution* out) {
    const int64_t stamp = scan.stamp_ns;
    scan.stamp_ns += DtL();  // on the IMU clock from here on
    const int64_t t_k = scan.stamp_ns;
    if (first_sweep_ns_ == INT64_MIN) first_sweep_ns_ = t_k;
    last_sweep_ns_ = t_k;
    if (scan.points.empty()) {
      ++empty_sweeps_;
      return;
    }
    if (t_k <= last_.t_ns) {  // before the filter's start
      ++sweeps_before_start_;
      return;
    }
    int32_t dt_min = 0, dt_max = 0;
    for (const auto& p : scan.points) {
      dt_min = std::min(dt_min, p.dt_ns);
      dt_max = std::max(dt_max, p.dt_ns);
    }
    if (t_k + dt_max >= end_ns()) {  // past the IMU stream
      ++sweeps_past_end_;
      return;
    }
    AdvanceTo(t_k);
    auto traj = SweepTrajectory(t_k + dt_min, t_k + dt_max);
    if (!traj.ok() || !DeskewScan(*traj, ekf_.T_I_L(), &scan).ok()) {
      ++deskew_failed_;
      return;
    }
    ++out->scans;
    const Pose& T_W_Ik = ekf_.imu().nav.T_W_I;
    const Pose& T_I_L = ekf_.T_I_L();
    std::optional<Pose> predicted;
    if (ekf_.has_first_scan()) predicted = ekf_.PredictScanPose();
    if (!*matcher) matcher->emplace(MatcherOptionsFor(scan, d_.MatcherBase()));
    const ScanMatch m = (*matcher)->Add(stamp, FilterScan(scan, d_.scan_filter), predicted);
    int node = -1;
    if (m.accepted) {
      ++out->scans_matched;
      if (!ekf_.has_first_scan()) {
        ekf_.UpdateScanPose(Pose(), Mat6::Zero());  // clones T_W_I1: L1 is this scan
        node = AddNode(stamp);
        first_scan_node = node;
      } else {
        const Mat6 cov = scan_noise.scale() * ScanCovariance(m.information, o_);
        const bool used = ekf_.UpdateScanPose(m.T_L1_Lk, cov, m.keyframe);
        scan_noise.Add(ekf_.last_chi2());
        node = AddNode(stamp);
        // Kept against L1 for the batch, which chooses its own reference.
        if (used) scan_poses.push_back({first_scan_node, node, m.T_L1_Lk, cov});
      }
    } else {
      ++refused_[m.reason.substr(0, m.reason.find_first_of("0123456789"))];
    }
    PlanePairObservation plane;
    if (mode_ == CalibrationMode::kJoint && FindSweepBoardPlane(d_, o_, scan, T_W_Ik, T_I_L, DtC(), &plane)) {
      ++out->planes_found;
      ekf_.HoldScanPlane(plane.plane_L, plane.covariance_L);
      plane.scan_node = node < 0 ? AddNode(stamp) : node;
      pending_plane_ = plane;
    }
    Record();
  }

  void Finish() {
    AdvanceTo(end_ns());
    Record(true);
  }

  std::vector<FilterHistoryRow> history;
  std::vector<TrajectoryNode> nodes;
  int first_scan_node = -1;
  std::vector<ScanPoseObservation> scan_poses;
  std::vector<PlanePairObservation> plane_pairs;
  std::map<std::string, int64_t> refused_;
  int64_t deskew_failed_ = 0;
  // Sweeps not used, by cause, and the span of all sweeps (IMU clock).
  int64_t empty_sweeps_ = 0, sweeps_before_start_ = 0, sweeps_past_end_ = 0;
  int64_t first_sweep_ns_ = INT64_MIN, last_sweep_ns_ = INT64_MIN;
  InnovationScale scan_noise{6, 0};  ///< FilterRunOptions::scan_noise_block, set by the constructor

 private:
  void PropagateTo(int64_t t_ns) {
    while (k_ + 1 < imu_.size() && imu_[k_ + 1].t_ns <= t_ns) {
      if (imu_[k_ + 1].t_ns > last_.t_ns) ekf_.Propagate(last_, imu_[k_ + 1]);
      last_ = imu_[++k_];
      recent_.push_back({last_.t_ns, ekf_.imu().nav.T_W_I});
    }
    if (t_ns > last_.t_ns && k_ + 1 < imu_.size()) {
      const ImuSample m = InterpolateImu(last_, imu_[k_ + 1], t_ns);
      ekf_.Propagate(last_, m);
      last_ = m;
      recent_.push_back({last_.t_ns, ekf_.imu().nav.T_W_I});
    }
    while (recent_.size() > 2 && recent_.front().t_ns < t_ns - 500000000) recent_.pop_front();
  }

  // The filter's poses over [from, to]: the recent past as filtered, the
  // future as predicted by the IMU from the current state.
  StatusOr<PoseTrajectory> SweepTrajectory(int64_t from_ns, int64_t to_ns) const {
    std::vector<StampedPose> poses;
    for (const auto& p : recent_) {
      if (p.t_ns >= from_ns - 50000000 && p.t_ns < last_.t_ns) poses.push_back(p);
    }
    NavState x = ekf_.imu().nav;
    poses.push_back({last_.t_ns, x.T_W_I});
    ImuSample a = last_;
    for (size_t j = k_ + 1; j < imu_.size() && a.t_ns < to_ns; ++j) {
      if (imu_[j].t_ns <= a.t_ns) continue;
      x = IntegrateImu(x, a, imu_[j], ekf_.g_W(), ekf_.imu().b_g, ekf_.imu().b_a);
      a = imu_[j];
      poses.push_back({a.t_ns, x.T_W_I});
    }
    return PoseTrajectory::Create(std::move(poses));
  }

  void HandleFrame(const CameraFrame& f) {
    if (!UsesCamera(mode_)) return;
    // While T_I_C's translation is still uncertain (it starts at zero), the
    // corners enter with at least the start noise: a sub-pixel sigma on a
    // state 10 cm off linearises badly and the gate then refuses the rest.
    const double s_t = std::sqrt(ekf_.P().block<3, 3>(ExtrinsicEkf::kC + 3, ExtrinsicEkf::kC + 3).diagonal().maxCoeff());
    ekf_.set_pixel_sigma(s_t > o_.settled_translation_m ? std::max(o_.pixel_sigma, o_.start_pixel_sigma)
                                                        : o_.pixel_sigma);
    ekf_.UpdateCorners(*d_.camera, d_.corners_B, f.corners_px);
    const int node = AddNode();
    nodes[node].frame = static_cast<int>(next_frame_ - 1);
    if (mode_ == CalibrationMode::kJoint) {
      const PlaneCovariance cov_C = CameraPlaneNoise(f, d_.board_extent ? &*d_.board_extent : nullptr, o_);
      if (ekf_.UpdatePlanePair({f.n_C, f.d_C}, cov_C) && pending_plane_.scan_node >= 0) {
        pending_plane_.frame_node = node;
        pending_plane_.plane_C = {f.n_C, f.d_C};
        pending_plane_.covariance_C = cov_C;
        plane_pairs.push_back(pending_plane_);
      }
      pending_plane_ = PlanePairObservation{};
    }
    Record();
  }

  // The node at the filter's current time (one per distinct time); a
  // sweep's node keeps its LiDAR stamp.
  int AddNode(int64_t scan_stamp_ns = -1) {
    const ImuState& x = ekf_.imu();
    TrajectoryNode n{last_.t_ns, x.nav.T_W_I, x.nav.v_W, x.b_g, x.b_a, ekf_.rate().omega_I, -1, scan_stamp_ns};
    if (nodes.empty() || last_.t_ns - nodes.back().t_ns >= SecondsToNs(o_.min_node_gap_s)) {
      nodes.push_back(n);
    } else {
      n.frame = nodes.back().frame;
      if (n.scan_stamp_ns < 0) n.scan_stamp_ns = nodes.back().scan_stamp_ns;
      nodes.back() = n;
    }
    return static_cast<int>(nodes.size()) - 1;
  }

  void Record(bool force = false) {
    const double t = NsToSeconds(last_.t_ns - t0_);
    if (!force && !history.empty() && t - history.back().t_s < o_.history_period_s) return;
    const auto& P = ekf_.P();
    history.push_back({t, RpyXyz(ekf_.T_I_C()), RpyXyz(ekf_.T_I_L()),
                       ThreeSigma(P.block<6, 6>(ExtrinsicEkf::kC, ExtrinsicEkf::kC)),
                       ThreeSigma(P.block<6, 6>(ExtrinsicEkf::kL, ExtrinsicEkf::kL)), ekf_.dt_I_C(), ekf_.dt_I_L(),
                       3 * std::sqrt(std::max(0.0, P(ExtrinsicEkf::kDtC, ExtrinsicEkf::kDtC))),
                       3 * std::sqrt(std::max(0.0, P(ExtrinsicEkf::kDtL, ExtrinsicEkf::kDtL)))});
  }

  const CalibrationData& d_;
  CalibrationMode mode_;
  const FilterRunOptions& o_;
  ExtrinsicEkf& ekf_;
  const std::vector<ImuSample>& imu_;
  size_t k_;          // imu_[k_] is the last sample at or before the filter's time
  ImuSample last_;    // the (possibly interpolated) sample at the filter's time
  int64_t t0_;
  size_t next_frame_ = 0;
  std::deque<StampedPose> recent_;
  PlanePairObservation pending_plane_;
};

}  // namespace

StatusOr<FilterSolution> RunExtrinsicFilter(const CalibrationData& d, CalibrationMode mode,
                                            const FilterRunOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (d.imu == nullptr || d.imu->size() < 2) return Status::Error("the filter needs the IMU stream");
  const std::vector<ImuSample>& imu = *d.imu;
  if (UsesCamera(mode) && (d.camera == nullptr || d.frames.empty())) {
    return Status::Error("mode " + CalibrationModeName(mode) + " needs accepted board images, and there are none");
  }
  if (UsesLidar(mode) && (d.source == nullptr || d.lidar_topic.empty())) {
    return Status::Error("mode " + CalibrationModeName(mode) +
                         " needs the LiDAR topic (--lidar-topic or lidar.topic in the rig YAML)");
  }

  // Initial state.
  ImuState x0;
  x0.b_g = d.still.b_g;
  Vec3 g_W;
  int64_t t0;
  ExtrinsicEkf::MatX P0 = ExtrinsicEkf::MatX::Zero();
  Vec3 s_theta, s_p, s_v;
  double s_gravity;
  const Vec3 g_I_still = d.still.g_I;
  if (UsesCamera(mode)) {
    // The first image whose time on the IMU clock lies inside the IMU stream.
    const int64_t dt_C = SecondsToNs(d.dt_I_C0);
    size_t i0 = 0;
    while (i0 + 1 < d.frames.size() && d.frames[i0]->stamp_ns + dt_C <= imu.front().t_ns) ++i0;
    const CameraFrame& f0 = *d.frames[i0];
    t0 = f0.stamp_ns + dt_C;
    x0.nav.T_W_I = f0.board.T_C_B.Inverse() * d.T_I_C0.Inverse();
    // Gravity in I at the first image, carried from the still start by the gyro.
    if (d.gyro == nullptr || !d.gyro->Covers(t0) || !d.gyro->Covers(imu.front().t_ns)) {
      return Status::Error("the camera modes need the gyro's orientation over the recording (CalibrationData::gyro)");
    }
    const Quat q_I0_I = d.gyro->At(imu.front().t_ns).q.conjugate() * d.gyro->At(t0).q;
    g_W = x0.nav.T_W_I.q * (q_I0_I.conjugate() * g_I_still);
    const bool still = NsToSeconds(t0 - imu.front().t_ns) < d.still.duration_s;
    s_theta = Vec3::Constant(2 * kDeg);
    s_p = Vec3::Constant(0.3);
    s_v = Vec3::Constant(still ? 0.01 : 1.0);
    s_gravity = 2 * kDeg;
  } else {
    t0 = imu.front().t_ns;
    x0.nav.T_W_I = Pose(d.still.q_W_I, Vec3::Zero());
    g_W = d.still.q_W_I * g_I_still;
    s_theta = Vec3::Constant(1e-4);  // the gauge: W is this pose
    s_p = Vec3::Constant(1e-4);
    s_v = Vec3::Constant(0.01);
    s_gravity = 2 * kDeg;
  }
  if (t0 < imu.front().t_ns || t0 >= imu.back().t_ns) {
    return Status::Error("the first board image is outside the IMU stream");
  }
  size_t k = 0;
  while (k + 1 < imu.size() && imu[k + 1].t_ns <= t0) ++k;
  const ImuSample start = imu[k].t_ns == t0 ? imu[k] : InterpolateImu(imu[k], imu[k + 1], t0);
  P0.diagonal().head<29>() << s_theta.cwiseAbs2(), s_p.cwiseAbs2(), s_v.cwiseAbs2(), Vec3::Constant(1e-6),
      Vec3::Constant(0.04), Eigen::Vector2d::Constant(s_gravity * s_gravity), d.sigma_I_C0.cwiseAbs2(),
      d.sigma_I_L0.cwiseAbs2();
  if (UsesCamera(mode)) P0(ExtrinsicEkf::kDtC, ExtrinsicEkf::kDtC) = d.sigma_dt_I_C0 * d.sigma_dt_I_C0;
  if (UsesLidar(mode)) P0(ExtrinsicEkf::kDtL, ExtrinsicEkf::kDtL) = d.sigma_dt_I_L0 * d.sigma_dt_I_L0;
  ExtrinsicEkf::Options eo;
  eo.pixel_sigma = o.pixel_sigma;
  eo.gate_probability = 0.999;
  eo.model_odometry_drift = o.model_odometry_drift;
  ExtrinsicEkf ekf(x0, g_W, d.T_I_C0, d.T_I_L0, d.dt_I_C0, d.dt_I_L0, P0, d.noise, eo);
  FilterDriver driver(d, mode, o, &ekf, k, start);

  FilterSolution out;
  out.mode = mode;
  if (UsesLidar(mode)) {
    std::optional<ScanToMapMatcher> matcher;
    LVICALIB_RETURN_IF_ERROR(d.ForEachSweep("filter (" + CalibrationModeName(mode) + ")", o.progress,
                                            [&](LidarScan&& scan) { driver.HandleScan(std::move(scan), &matcher, &out); }));
    if (out.scans_matched < 10) {
      std::string why;
      for (const auto& [reason, n] : driver.refused_) why += "; refused (" + reason + "...) " + std::to_string(n);
      if (driver.deskew_failed_ > 0) why += "; outside the IMU stream " + std::to_string(driver.deskew_failed_);
      if (driver.empty_sweeps_ > 0) why += "; without a valid point " + std::to_string(driver.empty_sweeps_);
      if (out.scans == 0 && driver.sweeps_before_start_ + driver.sweeps_past_end_ > 0) {
        // No sweep inside the IMU stream at all: a clock problem, not a matching one.
        char span[300];
        std::snprintf(span, sizeof(span),
                      ": none of the %lld sweeps lies within the IMU stream (sweeps %.3f to %.3f s, IMU %.3f "
                      "to %.3f s on the IMU clock); the LiDAR and IMU stamps are not on one clock",
                      static_cast<long long>(driver.sweeps_before_start_ + driver.sweeps_past_end_),
                      NsToSeconds(driver.first_sweep_ns_), NsToSeconds(driver.last_sweep_ns_),
                      NsToSeconds(d.imu->front().t_ns), NsToSeconds(d.imu->back().t_ns));
        return Status::Error(d.source->path() + " '" + d.lidar_topic + "'" + span);
      }
      return Status::Error(d.source->path() + " '" + d.lidar_topic + "': the filter's scan matching matched only " +
                           std::to_string(out.scans_matched) + " of " + std::to_string(out.scans) + " sweeps" + why +
                           " (point noise " + std::to_string(1e3 * d.lidar_point_noise_m) +
                           " mm): the LiDAR-IMU extrinsic cannot be estimated");
    }
    for (const auto& [why, n] : driver.refused_) {
      out.warnings.push_back(std::to_string(n) + " sweeps not matched (" + why + "...)");
    }
    if (driver.deskew_failed_ > 0) {
      out.warnings.push_back(std::to_string(driver.deskew_failed_) + " sweeps outside the filter's IMU span");
    }
  }
  driver.Finish();

  out.T_I_C = ekf.T_I_C();
  out.T_I_L = ekf.T_I_L();
  out.covariance = ekf.P().block<12, 12>(ExtrinsicEkf::kC, ExtrinsicEkf::kC);
  out.dt_I_C_s = ekf.dt_I_C();
  out.dt_I_L_s = ekf.dt_I_L();
  {
    int idx[14];
    for (int i = 0; i < 12; ++i) idx[i] = ExtrinsicEkf::kC + i;
    idx[12] = ExtrinsicEkf::kDtC;
    idx[13] = ExtrinsicEkf::kDtL;
    for (int i = 0; i < 14; ++i)
      for (int j = 0; j < 14; ++j) out.covariance_with_offsets(i, j) = ekf.P()(idx[i], idx[j]);
  }
  out.g_W = ekf.g_W();
  out.b_g = ekf.imu().b_g;
  out.b_a = ekf.imu().b_a;
  out.corner_updates = ekf.updates();
  out.scan_updates = ekf.scan_updates();
  out.plane_updates = ekf.plane_updates();
  out.rejected = ekf.rejected();
  out.singular_updates = ekf.singular();
  if (out.singular_updates > 0) {
    LOG(WARNING) << "filter (" << CalibrationModeName(mode) << "): " << out.singular_updates
                 << " updates refused, their innovation covariance not positive definite";
  }
  out.corner_gated = ekf.corner_gated();
  out.scan_gated = ekf.scan_gated();
  out.plane_gated = ekf.plane_gated();
  out.history = std::move(driver.history);
  out.nodes = std::move(driver.nodes);
  out.first_scan_node = driver.first_scan_node;
  out.scan_poses = std::move(driver.scan_poses);
  out.scan_noise_scale = driver.scan_noise.scale();
  out.plane_pairs = std::move(driver.plane_pairs);
  if (!out.T_I_C.Matrix().allFinite() || !out.T_I_L.Matrix().allFinite() || !out.covariance.allFinite()) {
    return Status::Error("the filter diverged (non-finite state) in mode " + CalibrationModeName(mode));
  }
  // Directions the data did not inform: sigma still above half its prior.
  static const char* kDof[6] = {"roll", "pitch", "yaw", "x", "y", "z"};
  auto check = [&](const char* name, const Vec6& sigma, const Vec6& prior) {
    for (int i = 0; i < 6; ++i) {
      if (sigma(i) > 0.5 * prior(i)) {
        out.warnings.push_back(std::string(name) + " " + kDof[i] + " is weakly observed: 1-sigma " +
                               std::to_string(i < 3 ? sigma(i) / kDeg : sigma(i)) + (i < 3 ? " deg" : " m") +
                               " against a prior of " + std::to_string(i < 3 ? prior(i) / kDeg : prior(i)));
      }
    }
  };
  if (UsesCamera(mode)) check("T_I_C", out.SigmaI_C(), d.sigma_I_C0);
  if (UsesLidar(mode)) check("T_I_L", out.SigmaI_L(), d.sigma_I_L0);
  auto check_dt = [&](const char* name, double sigma, double prior) {
    if (prior > 0 && sigma > 0.5 * prior) {
      out.warnings.push_back(std::string(name) + " is weakly observed: 1-sigma " + std::to_string(sigma * 1e3) +
                             " ms against a prior of " + std::to_string(prior * 1e3) + " ms");
    }
  };
  if (UsesCamera(mode)) check_dt("dt_I_C", out.SigmaDtI_C(), d.sigma_dt_I_C0);
  if (UsesLidar(mode)) check_dt("dt_I_L", out.SigmaDtI_L(), d.sigma_dt_I_L0);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace lvicalib
