#include "filter_driver.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "lvicalib/imu_integration.h"
#include "lvicalib/units.h"

namespace lvicalib {

FilterDriver::FilterDriver(const CalibrationData& d, CalibrationMode mode, const FilterRunOptions& o,
                           ExtrinsicEkf* ekf, size_t k, const ImuSample& start)
    : d_(d), mode_(mode), o_(o), ekf_(*ekf), imu_(*d.imu), k_(k), last_(start), t0_(start.t_ns) {
  recent_.push_back({start.t_ns, ekf_.imu().nav.T_W_I});
  scan_noise = InnovationScale(6, o.scan_noise_block);
  filter_scan_model_ = o.measurement;
  filter_scan_model_.scan_covariance_scale *= o.scan_covariance_scale;
  filter_scan_model_.scan_rotation_floor_deg =
      std::hypot(o.measurement.scan_rotation_floor_deg, o.scan_rotation_floor_deg);
  filter_scan_model_.scan_translation_floor_m =
      std::hypot(o.measurement.scan_translation_floor_m, o.scan_translation_floor_m);
  while (next_frame_ < d_.frames.size() && FrameTime(*d_.frames[next_frame_]) <= t0_) ++next_frame_;
}

void FilterDriver::AdvanceTo(int64_t t_ns) {
  while (next_frame_ < d_.frames.size() && FrameTime(*d_.frames[next_frame_]) <= t_ns) {
    const CameraFrame& f = *d_.frames[next_frame_++];
    const int64_t t_f = FrameTime(f);
    if (t_f <= last_.t_ns) continue;  // the offset moved it behind the filter's time
    PropagateTo(t_f);
    HandleFrame(f);
  }
  PropagateTo(t_ns);
}

double FilterDriver::BoardPrediction3Sigma(const Pose& T_W_I, const Pose& T_I_L) const {
  // x_L = R_I_L^T (x_I - t_I_L), x_I = R_W_I^T (x_W - t_W_I), for the
  // board's centre x_W (W is the board's frame). Under lie.h's Plus,
  // R Exp(dtheta) and t + dt: d x_L / d theta_W_I = R_I_L^T [x_I]x,
  // d x_L / d t_W_I = -R_I_L^T R_W_I^T, d x_L / d theta_I_L = [x_L]x,
  // d x_L / d t_I_L = -R_I_L^T.
  const BoardExtent& e = *d_.board_extent;
  const Vec3 x_W(0.5 * (e.x_min + e.x_max), 0.5 * (e.y_min + e.y_max), 0.0);
  const Mat3 R_W_I = T_W_I.q.toRotationMatrix(), R_I_L = T_I_L.q.toRotationMatrix();
  const Vec3 x_I = R_W_I.transpose() * (x_W - T_W_I.t);
  const Vec3 x_L = R_I_L.transpose() * (x_I - T_I_L.t);
  Eigen::Matrix<double, 3, 12> J;
  J.block<3, 3>(0, 0) = R_I_L.transpose() * Skew(x_I);
  J.block<3, 3>(0, 3) = -R_I_L.transpose() * R_W_I.transpose();
  J.block<3, 3>(0, 6) = Skew(x_L);
  J.block<3, 3>(0, 9) = -R_I_L.transpose();
  const auto& P = ekf_.P();
  Eigen::Matrix<double, 12, 12> C;
  C.topLeftCorner<6, 6>() = P.block<6, 6>(0, 0);
  C.topRightCorner<6, 6>() = P.block<6, 6>(0, ExtrinsicEkf::kL);
  C.bottomLeftCorner<6, 6>() = P.block<6, 6>(ExtrinsicEkf::kL, 0);
  C.bottomRightCorner<6, 6>() = P.block<6, 6>(ExtrinsicEkf::kL, ExtrinsicEkf::kL);
  const Mat3 cov = J * C * J.transpose();
  const double top = Eigen::SelfAdjointEigenSolver<Mat3>(0.5 * (cov + cov.transpose())).eigenvalues().maxCoeff();
  return 3.0 * std::sqrt(std::max(0.0, top));
}

void FilterDriver::HandleScan(LidarScan&& scan, std::optional<ScanToMapMatcher>* matcher, FilterSolution* out) {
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
      const Mat6 cov = scan_noise.scale() * ScanCovariance(m.information, filter_scan_model_);
      const bool used = ekf_.UpdateScanPose(m.T_L1_Lk, cov, m.keyframe);
      scan_noise.Add(ekf_.last_chi2());
      node = AddNode(stamp);
      // Kept against L1 for the batch, which chooses its own reference, with
      // the measurement model's covariance (the batch estimates its scale).
      if (used) scan_poses.push_back({first_scan_node, node, m.T_L1_Lk, ScanCovariance(m.information, o_.measurement)});
    }
  } else {
    ++refused_[m.reason.substr(0, m.reason.find_first_of("0123456789"))];
  }
  PlanePairObservation plane;
  if (mode_ == CalibrationMode::kJoint && d_.board_extent &&
      BoardPrediction3Sigma(T_W_Ik, T_I_L) > o_.measurement.board_plane.margin_m) {
    ++out->planes_not_searched;
  } else if (mode_ == CalibrationMode::kJoint &&
             FindSweepBoardPlane(d_, o_.measurement, scan, T_W_Ik, T_I_L, DtC(), &plane)) {
    ++out->planes_found;
    ekf_.HoldScanPlane(plane.plane_L, plane.covariance_L);
    plane.scan_node = node < 0 ? AddNode(stamp) : node;
    pending_plane_ = plane;
  }
  Record();
}

void FilterDriver::Finish() {
  AdvanceTo(end_ns());
  Record(true);
}

void FilterDriver::PropagateTo(int64_t t_ns) {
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

StatusOr<PoseTrajectory> FilterDriver::SweepTrajectory(int64_t from_ns, int64_t to_ns) const {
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

void FilterDriver::HandleFrame(const CameraFrame& f) {
  if (!UsesCamera(mode_)) return;
  // While T_I_C's translation is still uncertain (it starts at zero), the
  // corners enter with at least the start noise: a sub-pixel sigma on a
  // state 10 cm off linearises badly and the gate then refuses the rest.
  const double s_t = std::sqrt(ekf_.P().block<3, 3>(ExtrinsicEkf::kC + 3, ExtrinsicEkf::kC + 3).diagonal().maxCoeff());
  ekf_.set_pixel_sigma(s_t > o_.settled_translation_m ? std::max(o_.measurement.pixel_sigma, o_.start_pixel_sigma)
                                                      : o_.measurement.pixel_sigma);
  std::vector<Vec3> X_B;
  std::vector<Eigen::Vector2d> z_px;
  for (size_t i = 0; i < f.corners_px.size(); ++i) {
    const size_t id = static_cast<size_t>(CornerId(f, i));
    if (id >= d_.corners_B.size()) continue;
    X_B.push_back(d_.corners_B[id]);
    z_px.push_back(f.corners_px[i]);
  }
  ekf_.UpdateCorners(*d_.camera, X_B, z_px);
  const int node = AddNode();
  nodes[node].frame = static_cast<int>(next_frame_ - 1);
  if (mode_ == CalibrationMode::kJoint) {
    const PlaneCovariance cov_C = CameraPlaneNoise(f, d_.board_extent ? &*d_.board_extent : nullptr, o_.measurement);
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

int FilterDriver::AddNode(int64_t scan_stamp_ns) {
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

void FilterDriver::Record(bool force) {
  const double t = NsToSeconds(last_.t_ns - t0_);
  if (!force && !history.empty() && t - history.back().t_s < o_.history_period_s) return;
  const auto& P = ekf_.P();
  history.push_back({t, RpyXyzDegM(ekf_.T_I_C()), RpyXyzDegM(ekf_.T_I_L()),
                     3.0 * SigmaDegM(P.block<6, 6>(ExtrinsicEkf::kC, ExtrinsicEkf::kC)),
                     3.0 * SigmaDegM(P.block<6, 6>(ExtrinsicEkf::kL, ExtrinsicEkf::kL)), ekf_.dt_I_C(), ekf_.dt_I_L(),
                     3 * std::sqrt(std::max(0.0, P(ExtrinsicEkf::kDtC, ExtrinsicEkf::kDtC))),
                     3 * std::sqrt(std::max(0.0, P(ExtrinsicEkf::kDtL, ExtrinsicEkf::kDtL)))});
}

}  // namespace lvicalib
