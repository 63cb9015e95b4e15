#include "batch_problem.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <ceres/normal_prior.h>

#include "factors/bias_random_walk_factor.h"
#include "factors/camera_imu_reprojection_factor.h"
#include "factors/camera_lidar_plane_factor.h"
#include "factors/extrinsic_prior_factor.h"
#include "factors/imu_preintegration_factor.h"
#include "factors/lidar_imu_pose_drift_factor.h"
#include "factors/lidar_imu_pose_factor.h"
#include "factors/scan_drift_walk_factor.h"
#include "lvicalib/progress.h"
#include "lvicalib/residuals/camera_imu_reprojection.h"
#include "lvicalib/residuals/camera_lidar_plane.h"
#include "lvicalib/residuals/lidar_imu_pose.h"
#include "lvicalib/units.h"
#include "lvicalib/threads.h"

namespace lvicalib {
namespace {

ceres::LossFunction* MakeLoss(const std::string& kind, double scale) {
  if (kind == "huber") return new ceres::HuberLoss(scale);
  if (kind == "cauchy") return new ceres::CauchyLoss(scale);
  return nullptr;
}

// A series of whitened errors `w` (`rows` a member, in time order) split
// into white noise of variance `white` and a random walk whose steps have
// variance `drift` (averaged over the rows): the increments d_k = w_k -
// w_(k-1) of such a series have variance 2 white + drift and lag-1
// autocovariance -white. False with fewer than 4 members.
bool WhiteAndDrift(const std::vector<double>& w, int rows, double* white, double* drift) {
  const int n = static_cast<int>(w.size()) / rows;
  if (n < 4) return false;
  double var = 0, cov1 = 0;
  for (int j = 0; j < rows; ++j) {
    std::vector<double> d(n - 1);
    double mean = 0;
    for (int i = 1; i < n; ++i) mean += (d[i - 1] = w[i * rows + j] - w[(i - 1) * rows + j]) / (n - 1);
    double v = 0, c = 0;
    for (int i = 0; i + 1 < n; ++i) v += std::pow(d[i] - mean, 2) / (n - 2);
    for (int i = 0; i + 2 < n; ++i) c += (d[i] - mean) * (d[i + 1] - mean) / (n - 3);
    var += v / rows;
    cov1 += c / rows;
  }
  *white = -cov1;
  *drift = var - 2 * *white;
  return true;
}

// D C D with D = diag(sqrt(rotation) x3, sqrt(translation) x3).
Mat6 ScaledAxes(const Mat6& C, double rotation, double translation) {
  Vec6 d;
  d << Vec3::Constant(std::sqrt(rotation)), Vec3::Constant(std::sqrt(translation));
  return d.asDiagonal() * C * d.asDiagonal();
}

}  // namespace

ScanNoiseSplit SplitScanNoise(const Observations& obs, const State& s, const std::vector<TrajectoryNode>& nodes) {
  ScanNoiseSplit out;
  std::vector<double> rot, tr;
  for (const ScanPoseObservation& m : obs.scans) {
    if (m.reference_node == m.node) continue;
    const Vec6 e = LidarImuPoseResidual(
        m.T_Lref_Lk, ScanShift(nodes[m.reference_node]).At(s.NodePose(m.reference_node), s.dt_I_L),
        ScanShift(nodes[m.node]).At(s.NodePose(m.node), s.dt_I_L), s.L());
    const Eigen::LLT<Mat3> lr(m.covariance.topLeftCorner<3, 3>()), lt(m.covariance.bottomRightCorner<3, 3>());
    if (lr.info() != Eigen::Success || lt.info() != Eigen::Success) continue;
    const Vec3 wr = lr.matrixL().solve(Vec3(e.head<3>())), wt = lt.matrixL().solve(Vec3(e.tail<3>()));
    rot.insert(rot.end(), wr.data(), wr.data() + 3);
    tr.insert(tr.end(), wt.data(), wt.data() + 3);
  }
  out.sweeps = static_cast<int>(rot.size() / 3);
  if (!WhiteAndDrift(rot, 3, &out.white_rotation, &out.drift_rotation) ||
      !WhiteAndDrift(tr, 3, &out.white_translation, &out.drift_translation)) {
    out.why = "fewer than 4 scan poses (" + std::to_string(out.sweeps) + ")";
    return out;
  }
  if (!(out.white_rotation > 0) || !(out.white_translation > 0)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "the scan poses' increments show no per-sweep noise (white variance %.3g rotation, %.3g "
                  "translation of the matcher's, over %d sweeps)",
                  out.white_rotation, out.white_translation, out.sweeps);
    out.why = buf;
    return out;
  }
  // A drift the increments cannot tell from none (q <= 0 by chance): the
  // walk's steps are held to the white variance over the sweeps squared,
  // a drift whose whole growth over the recording stays below one sweep's
  // own noise.
  const double n2 = static_cast<double>(out.sweeps) * out.sweeps;
  out.drift_rotation = std::max(out.drift_rotation, out.white_rotation / n2);
  out.drift_translation = std::max(out.drift_translation, out.white_translation / n2);
  out.ok = true;
  return out;
}

Status BatchProblem::Preintegrate(const std::vector<TrajectoryNode>& nodes, const State& s) {
  pre_.clear();
  const ImuNoiseDensities n{d_.noise.gyroscope_noise_density, d_.noise.accelerometer_noise_density,
                            d_.noise.gyroscope_random_walk, d_.noise.accelerometer_random_walk};
  for (size_t k = 0; k + 1 < nodes.size(); ++k) {
    auto p = ImuPreintegration::Create(*d_.imu, nodes[k].t_ns, nodes[k + 1].t_ns, s.Bg(k), s.Ba(k), n);
    if (!p.ok()) return p.status().WithContext("node " + std::to_string(k));
    pre_.push_back(std::make_unique<ImuPreintegration>(std::move(p).value()));
  }
  return Status::Ok();
}

int BatchProblem::Reintegrate(const State& s) {
  int count = 0;
  for (size_t k = 0; k < pre_.size(); ++k) {
    if ((s.Bg(k) - pre_[k]->b_g0()).norm() > o_.reintegrate_gyro_bias ||
        (s.Ba(k) - pre_[k]->b_a0()).norm() > o_.reintegrate_accel_bias) {
      pre_[k]->Reintegrate(s.Bg(k), s.Ba(k));
      ++count;
    }
  }
  return count;
}

Status BatchProblem::Build(State* s, const std::vector<TrajectoryNode>& nodes, const Observations& obs) {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(po);
  data_blocks_.clear();
  prior_blocks_.clear();
  corner_blocks_.clear();
  pose_blocks_.clear();
  plane_blocks_.clear();
  imu_blocks_.clear();
  bias_blocks_.clear();
  drift_blocks_.clear();
  corner_of_block_.clear();
  scan_of_block_.clear();
  plane_of_block_.clear();
  obs_ = obs;
  auto& P = *problem_;
  for (size_t k = 0; k < nodes.size(); ++k) {
    P.AddParameterBlock(s->pose[k].data(), 7, &pose_manifold_);
    P.AddParameterBlock(s->vb[k].data(), 9);
  }
  P.AddParameterBlock(s->g.data(), 3, &sphere_);
  const bool cam = UsesCamera(mode_), lidar = UsesLidar(mode_);
  if (cam) P.AddParameterBlock(s->T_I_C.data(), 7, &pose_manifold_);
  if (lidar) P.AddParameterBlock(s->T_I_L.data(), 7, &pose_manifold_);
  // Clock offsets: free with a prior width, held at their values when it is 0.
  // The nodes stay where the filter placed them, so an offset may move
  // only as far as the first-order shift holds (BatchOptions).
  auto offset_block = [&](double* dt, double sigma0, double placed) {
    P.AddParameterBlock(dt, 1);
    if (!(sigma0 > 0)) {
      P.SetParameterBlockConstant(dt);
      return;
    }
    P.SetParameterLowerBound(dt, 0, placed - o_.max_offset_change_s);
    P.SetParameterUpperBound(dt, 0, placed + o_.max_offset_change_s);
  };
  if (cam) offset_block(&s->dt_I_C, d_.sigma_dt_I_C0, dt_I_C_placed_);
  if (lidar) offset_block(&s->dt_I_L, d_.sigma_dt_I_L0, dt_I_L_placed_);
  for (size_t k = 0; k + 1 < nodes.size(); ++k) {
    auto imu = std::make_unique<ImuPreintegrationFactor>(pre_[k].get());
    if (!imu->ok()) {
      return Status::Error(imu->failure() + " between the nodes at " + std::to_string(nodes[k].t_ns) +
                           " and " + std::to_string(nodes[k + 1].t_ns) + " ns (IMU stamps)");
    }
    data_blocks_.push_back(P.AddResidualBlock(imu.release(), nullptr,
                                              s->pose[k].data(), s->vb[k].data(), s->pose[k + 1].data(),
                                              s->vb[k + 1].data(), s->g.data()));
    imu_blocks_.push_back(data_blocks_.back());
    data_blocks_.push_back(P.AddResidualBlock(
        new BiasRandomWalkFactor(pre_[k]->dt(), d_.noise.gyroscope_random_walk, d_.noise.accelerometer_random_walk),
        nullptr, s->vb[k].data(), s->vb[k + 1].data()));
    bias_blocks_.push_back(data_blocks_.back());
  }
  if (cam) {
    for (size_t k = 0; k < nodes.size(); ++k) {
      if (nodes[k].frame < 0) continue;
      const CameraFrame& f = *d_.frames[nodes[k].frame];
      const Pose T_W_I = FrameShift(d_, nodes[k]).At(s->NodePose(k), s->dt_I_C);
      for (size_t i = 0; i < f.corners_px.size(); ++i) {
        const size_t id = static_cast<size_t>(CornerId(f, i));
        if (id >= d_.corners_B.size()) continue;
        // A corner the lens model cannot project at the initial state
        // (behind the camera, or past a strong distortion's valid radius)
        // would fail the whole solve at its start: it is left out.
        Eigen::Vector2d r0;
        if (!CameraImuReprojectionResidual(*d_.camera, d_.corners_B[id], f.corners_px[i], T_W_I, s->C(), &r0)) {
          ++corners_left_out_;
          continue;
        }
        data_blocks_.push_back(P.AddResidualBlock(
            new CameraImuReprojectionFactor(d_.camera, d_.corners_B[id], f.corners_px[i], m_.pixel_sigma,
                                            FrameShift(d_, nodes[k])),
            MakeLoss(o_.loss, o_.loss_scale_px / m_.pixel_sigma), s->pose[k].data(), s->T_I_C.data(),
            &s->dt_I_C));
        corner_blocks_.push_back(data_blocks_.back());
        corner_of_block_.push_back({static_cast<int>(k), static_cast<int>(i)});
      }
    }
  }
  if (lidar && scan_drift_.ok) {
    // The drift as a state (BatchOptions::scan_pose_drift): a walk over the
    // matched sweeps in time order from the first, each step's growth the
    // sweep's matcher covariance times the drift scale times the sweeps'
    // spacing in sweep periods (the median spacing: a dropped sweep lets
    // the map drift for two).
    if (s->drift.size() != obs.scans.size()) s->drift.assign(obs.scans.size(), std::array<double, 6>{});
    std::vector<double> gaps;
    for (size_t j = 1; j < obs.scans.size(); ++j) {
      gaps.push_back(static_cast<double>(nodes[obs.scans[j].node].t_ns - nodes[obs.scans[j - 1].node].t_ns));
    }
    std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
    const double period_ns = gaps.empty() ? 1.0 : std::max(1.0, gaps[gaps.size() / 2]);
    double* previous = nullptr;
    int64_t previous_t_ns = nodes[obs.first_scan_node].t_ns;
    for (size_t j = 0; j < obs.scans.size(); ++j) {
      const ScanPoseObservation& m = obs.scans[j];
      if (m.reference_node == m.node) continue;
      const Mat6 white = ScaledAxes(m.covariance, scan_drift_.white_rotation, scan_drift_.white_translation);
      auto f = std::make_unique<LidarImuPoseDriftFactor>(m.T_Lref_Lk, white, ScanShift(nodes[m.reference_node]),
                                                         ScanShift(nodes[m.node]));
      const double spacing =
          std::max(1.0, static_cast<double>(nodes[m.node].t_ns - previous_t_ns) / period_ns);
      auto walk = std::make_unique<ScanDriftWalkFactor>(
          spacing * ScaledAxes(m.covariance, scan_drift_.drift_rotation, scan_drift_.drift_translation),
          previous == nullptr);
      if (!f->ok() || !walk->ok()) {
        if (numerically_dropped_++ == 0) first_drop_ = f->ok() ? walk->failure() : f->failure();
        continue;
      }
      double* d_k = s->drift[j].data();
      P.AddParameterBlock(d_k, 6);
      data_blocks_.push_back(P.AddResidualBlock(f.release(), MakeLoss(o_.loss, o_.loss_scale_sigma),
                                                s->pose[m.reference_node].data(), s->pose[m.node].data(),
                                                s->T_I_L.data(), &s->dt_I_L, d_k));
      pose_blocks_.push_back(data_blocks_.back());
      scan_of_block_.push_back(static_cast<int>(j));
      std::vector<double*> walk_blocks;
      if (previous != nullptr) walk_blocks.push_back(previous);
      walk_blocks.push_back(d_k);
      data_blocks_.push_back(P.AddResidualBlock(walk.release(), nullptr, walk_blocks));
      drift_blocks_.push_back(data_blocks_.back());
      previous = d_k;
      previous_t_ns = nodes[m.node].t_ns;
    }
  } else if (lidar) {
    s->drift.clear();
    for (size_t j = 0; j < obs.scans.size(); ++j) {
      const ScanPoseObservation& m = obs.scans[j];
      if (m.reference_node == m.node) continue;  // one pose block twice (closer than a node gap)
      // The batch's scan-pose model on the measurement model's covariance
      // (BatchOptions::scan_covariance_scale and floors), times the
      // filter's innovation factor and the batch's own variance scale.
      Mat6 cov = InflatedScanCovariance(m.covariance, o_.scan_covariance_scale, o_.scan_rotation_floor_deg,
                                        o_.scan_translation_floor_m);
      if (pose_axis_variance_ != Vec6::Ones()) {
        const Vec6 d = pose_axis_variance_.cwiseSqrt();
        cov = d.asDiagonal() * cov * d.asDiagonal();
      }
      auto f = std::make_unique<LidarImuPoseFactor>(m.T_Lref_Lk, filter_scan_noise_scale_ * pose_noise_scale_ * cov,
                                                    ScanShift(nodes[m.reference_node]), ScanShift(nodes[m.node]));
      if (!f->ok()) {
        if (numerically_dropped_++ == 0) first_drop_ = f->failure();
        continue;
      }
      data_blocks_.push_back(P.AddResidualBlock(
          f.release(),
          MakeLoss(o_.loss, o_.loss_scale_sigma), s->pose[m.reference_node].data(), s->pose[m.node].data(),
          s->T_I_L.data(), &s->dt_I_L));
      pose_blocks_.push_back(data_blocks_.back());
      scan_of_block_.push_back(static_cast<int>(j));
    }
  }
  if (mode_ == CalibrationMode::kJoint) {
    for (size_t j = 0; j < obs.planes.size(); ++j) {
      const PlanePairObservation& pp = obs.planes[j];
      // A sweep and an image that share a node (closer than
      // FilterRunOptions::min_node_gap_s) would pass one pose block twice.
      if (pp.scan_node == pp.frame_node) continue;
      const PlaneNoise n{plane_noise_scale_ * pp.covariance_L, plane_noise_scale_ * pp.covariance_C};
      const ClockShift si = ScanShift(nodes[pp.scan_node]), sj = FrameShift(d_, nodes[pp.frame_node]);
      auto f = std::make_unique<CameraLidarPlaneFactor>(
          pp.plane_L, pp.plane_C, n, si.At(s->NodePose(pp.scan_node), s->dt_I_L),
          sj.At(s->NodePose(pp.frame_node), s->dt_I_C), s->L(), s->C(), si, sj);
      if (!f->ok()) {
        if (numerically_dropped_++ == 0) first_drop_ = f->failure();
        continue;
      }
      data_blocks_.push_back(P.AddResidualBlock(
          f.release(),
          MakeLoss(o_.loss, o_.loss_scale_sigma), s->pose[pp.scan_node].data(), s->pose[pp.frame_node].data(),
          s->T_I_L.data(), s->T_I_C.data(), &s->dt_I_L, &s->dt_I_C));
      plane_blocks_.push_back(data_blocks_.back());
      plane_of_block_.push_back(static_cast<int>(j));
    }
  }
  if (cam && o_.prior_T_I_C) {
    prior_blocks_.push_back(
        P.AddResidualBlock(new ExtrinsicPriorFactor(*o_.prior_T_I_C, o_.prior_sigma_I_C), nullptr, s->T_I_C.data()));
  }
  if (lidar && o_.prior_T_I_L) {
    prior_blocks_.push_back(
        P.AddResidualBlock(new ExtrinsicPriorFactor(*o_.prior_T_I_L, o_.prior_sigma_I_L), nullptr, s->T_I_L.data()));
  }
  if (cam && d_.prior_dt_I_C && d_.sigma_dt_I_C0 > 0) {
    // The camchain's timeshift_cam_imu, with the initial width.
    prior_blocks_.push_back(
        P.AddResidualBlock(new ceres::NormalPrior(ceres::Matrix::Constant(1, 1, 1.0 / d_.sigma_dt_I_C0),
                                                  ceres::Vector::Constant(1, *d_.prior_dt_I_C)),
                           nullptr, &s->dt_I_C));
  }
  // Gauge: the board fixes W with the camera; without it, the first node.
  if (!cam) P.SetParameterBlockConstant(s->pose[0].data());
  return Status::Ok();
}

ceres::Solver::Summary BatchProblem::Solve() {
  ceres::Solver::Options so;
  so.linear_solver_type =
      o_.linear_solver == "sparse_schur" ? ceres::SPARSE_SCHUR : ceres::SPARSE_NORMAL_CHOLESKY;
  so.num_threads = Threads();
  so.max_num_iterations = o_.max_iterations;
  so.function_tolerance = o_.function_tolerance;
  so.parameter_tolerance = o_.parameter_tolerance;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  // Progress: Ceres iterations against the iteration limit.
  struct Callback : public ceres::IterationCallback {
    explicit Callback(Progress* p) : progress(p) {}
    ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
      progress->Update(it.iteration);
      return ceres::SOLVER_CONTINUE;
    }
    Progress* progress;
  };
  Progress progress("batch solve (" + CalibrationModeName(mode_) + ")", o_.max_iterations,
                    o_.progress && Progress::DefaultEnabled());
  Callback callback(&progress);
  so.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem_.get(), &summary);
  progress.Finish();
  return summary;
}

int BatchProblem::Threads() const {
  return WorkerThreads(o_.threads);
}

ResidualRms BatchProblem::Rms(const State& s, const std::vector<TrajectoryNode>& nodes, const Observations& obs) const {
  ResidualRms r;
  double px = 0, rot = 0, tr = 0, ang = 0, dist = 0;
  int npx = 0;
  if (UsesCamera(mode_)) {
    for (size_t k = 0; k < nodes.size(); ++k) {
      if (nodes[k].frame < 0) continue;
      const CameraFrame& f = *d_.frames[nodes[k].frame];
      const Pose T_W_I = FrameShift(d_, nodes[k]).At(s.NodePose(k), s.dt_I_C);
      for (size_t i = 0; i < f.corners_px.size(); ++i) {
        const size_t id = static_cast<size_t>(CornerId(f, i));
        Eigen::Vector2d e;
        if (id < d_.corners_B.size() &&
            CameraImuReprojectionResidual(*d_.camera, d_.corners_B[id], f.corners_px[i], T_W_I, s.C(), &e)) {
          px += e.squaredNorm();
          ++npx;
        }
      }
    }
    r.pixels = npx ? std::sqrt(px / npx) : 0;
  }
  if (UsesLidar(mode_) && !obs.scans.empty()) {
    for (const auto& m : obs.scans) {
      const Vec6 e = LidarImuPoseResidual(
          m.T_Lref_Lk, ScanShift(nodes[m.reference_node]).At(s.NodePose(m.reference_node), s.dt_I_L),
          ScanShift(nodes[m.node]).At(s.NodePose(m.node), s.dt_I_L), s.L());
      rot += e.head<3>().squaredNorm();
      tr += e.tail<3>().squaredNorm();
    }
    r.pose_rotation_deg = std::sqrt(rot / obs.scans.size()) * kDegPerRad;
    r.pose_translation_m = std::sqrt(tr / obs.scans.size());
  }
  if (mode_ == CalibrationMode::kJoint && !obs.planes.empty()) {
    for (const auto& pp : obs.planes) {
      const Vec4 e = CameraLidarPlaneResidual(
          pp.plane_L, pp.plane_C, ScanShift(nodes[pp.scan_node]).At(s.NodePose(pp.scan_node), s.dt_I_L),
          FrameShift(d_, nodes[pp.frame_node]).At(s.NodePose(pp.frame_node), s.dt_I_C), s.L(), s.C());
      ang += e.head<3>().squaredNorm();
      dist += e(3) * e(3);
    }
    r.plane_angle_deg = std::sqrt(ang / obs.planes.size()) * kDegPerRad;
    r.plane_distance_m = std::sqrt(dist / obs.planes.size());
  }
  return r;
}

bool BatchProblem::WhitenedBlock(ceres::ResidualBlockId id, double* norm, double* weight) const {
  const int n = problem_->GetCostFunctionForResidualBlock(id)->num_residuals();
  std::vector<double> r(n);
  double cost = 0;
  *norm = 0;
  *weight = 1;
  if (!problem_->EvaluateResidualBlock(id, false, &cost, r.data(), nullptr)) return false;
  double sq = 0;
  for (double v : r) sq += v * v;
  *norm = std::sqrt(sq);
  if (const ceres::LossFunction* loss = problem_->GetLossFunctionForResidualBlock(id)) {
    double rho[3];
    loss->Evaluate(sq, rho);
    *weight = rho[1];
  }
  return true;
}

ObservationResiduals BatchProblem::Residuals(const State& s, const std::vector<TrajectoryNode>& nodes) const {
  ObservationResiduals out;
  out.pixel_sigma_px = m_.pixel_sigma;
  if (nodes.empty()) return out;
  const int64_t t0 = nodes.front().t_ns;
  auto seconds = [&](int node) { return 1e-9 * static_cast<double>(nodes[node].t_ns - t0); };
  for (size_t b = 0; b < corner_blocks_.size(); ++b) {
    const auto [k, i] = corner_of_block_[b];
    const CameraFrame& f = *d_.frames[nodes[k].frame];
    const Pose T_W_I = FrameShift(d_, nodes[k]).At(s.NodePose(k), s.dt_I_C);
    ObservationResiduals::Corner c;
    c.frame = nodes[k].frame;
    c.corner = CornerId(f, static_cast<size_t>(i));
    c.t_s = seconds(k);
    c.z_px = f.corners_px[i];
    double norm = 0;
    if (!CameraImuReprojectionResidual(*d_.camera, d_.corners_B[c.corner], f.corners_px[i], T_W_I, s.C(), &c.e_px) ||
        !WhitenedBlock(corner_blocks_[b], &norm, &c.weight)) {
      continue;
    }
    out.corners.push_back(c);
  }
  for (size_t b = 0; b < pose_blocks_.size(); ++b) {
    const ScanPoseObservation& m = obs_.scans[scan_of_block_[b]];
    const Vec6 e = LidarImuPoseResidual(
        m.T_Lref_Lk, ScanShift(nodes[m.reference_node]).At(s.NodePose(m.reference_node), s.dt_I_L),
        ScanShift(nodes[m.node]).At(s.NodePose(m.node), s.dt_I_L), s.L());
    ObservationResiduals::ScanPose p;
    p.t_s = seconds(m.node);
    p.rotation_deg = e.head<3>().norm() * kDegPerRad;
    p.translation_m = e.tail<3>().norm();
    if (WhitenedBlock(pose_blocks_[b], &p.whitened, &p.weight)) out.scan_poses.push_back(p);
  }
  for (size_t b = 0; b < plane_blocks_.size(); ++b) {
    const PlanePairObservation& pp = obs_.planes[plane_of_block_[b]];
    const Vec4 e = CameraLidarPlaneResidual(
        pp.plane_L, pp.plane_C, ScanShift(nodes[pp.scan_node]).At(s.NodePose(pp.scan_node), s.dt_I_L),
        FrameShift(d_, nodes[pp.frame_node]).At(s.NodePose(pp.frame_node), s.dt_I_C), s.L(), s.C());
    ObservationResiduals::Plane p;
    p.t_s = seconds(pp.scan_node);
    p.angle_deg = e.head<3>().norm() * kDegPerRad;
    p.distance_m = std::abs(e(3));
    if (WhitenedBlock(plane_blocks_[b], &p.whitened, &p.weight)) out.planes.push_back(p);
  }
  return out;
}

bool BatchProblem::WhitenedResiduals(const std::vector<ceres::ResidualBlockId>& blocks,
                                     std::vector<double>* r) const {
  ceres::Problem::EvaluateOptions eo;
  eo.residual_blocks = blocks;
  eo.apply_loss_function = false;
  eo.num_threads = Threads();
  return !blocks.empty() && problem_->Evaluate(eo, nullptr, r, nullptr, nullptr) && !r->empty();
}

double BatchProblem::WhitenedRms(const std::vector<ceres::ResidualBlockId>& blocks) const {
  std::vector<double> r;
  if (!WhitenedResiduals(blocks, &r)) return 0;
  double sum = 0;
  for (double v : r) sum += v * v;
  return std::sqrt(sum / r.size());
}

double BatchProblem::CorrelationInflation(const std::vector<ceres::ResidualBlockId>& blocks, int rows, int max_lag) const {
  if (blocks.size() < 10) return 1.0;
  std::vector<double> r;
  if (!WhitenedResiduals(blocks, &r) || r.size() != blocks.size() * rows) return 1.0;
  return CorrelationInflationOf(r, rows, max_lag);
}

double CorrelationInflationOf(const std::vector<double>& r, int rows, int max_lag) {
  const int n = static_cast<int>(r.size()) / rows;
  if (n < 10) return 1.0;
  std::vector<double> mean(rows, 0.0), var(rows, 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < rows; ++j) mean[j] += r[i * rows + j] / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < rows; ++j) var[j] += std::pow(r[i * rows + j] - mean[j], 2) / n;
  double inflation = 1.0;
  for (int k = 1; k <= std::min(max_lag, n / 4); ++k) {
    double rho = 0;
    for (int j = 0; j < rows; ++j) {
      if (!(var[j] > 0)) continue;
      double c = 0;
      for (int i = 0; i + k < n; ++i) c += (r[i * rows + j] - mean[j]) * (r[(i + k) * rows + j] - mean[j]);
      rho += c / ((n - k) * var[j]) / rows;
    }
    if (rho <= 0) break;
    inflation += 2 * rho;
  }
  return inflation;
}

PlaneDistanceSlope FitPlaneDistanceSlope(const std::vector<double>& d_C_m, const std::vector<double>& r_p_m,
                                         const std::vector<double>& weight, int max_lag) {
  PlaneDistanceSlope out;
  const size_t n = d_C_m.size();
  if (n < 10 || r_p_m.size() != n || weight.size() != n) return out;
  double sw = 0, sx = 0, sy = 0;
  for (size_t i = 0; i < n; ++i) {
    sw += weight[i];
    sx += weight[i] * d_C_m[i];
    sy += weight[i] * r_p_m[i];
  }
  if (!(sw > 0)) return out;
  const double x_bar = sx / sw, y_bar = sy / sw;
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxx += weight[i] * std::pow(d_C_m[i] - x_bar, 2);
    sxy += weight[i] * (d_C_m[i] - x_bar) * (r_p_m[i] - y_bar);
  }
  if (!(sxx > 0)) return out;
  out.slope = sxy / sxx;
  // White's variance of the slope, sum w^2 (x - x_bar)^2 e^2 / sxx^2, from
  // the residuals e about the line; their correlation in time order
  // inflates it as it does a mean's.
  std::vector<double> e(n), we(n);
  double meat = 0;
  for (size_t i = 0; i < n; ++i) {
    e[i] = r_p_m[i] - y_bar - out.slope * (d_C_m[i] - x_bar);
    we[i] = weight[i] * (d_C_m[i] - x_bar) * e[i];
    meat += we[i] * we[i];
  }
  out.inflation = std::max(1.0, CorrelationInflationOf(we, 1, max_lag));
  out.standard_error = std::sqrt(out.inflation * meat) / sxx;
  out.z = out.standard_error > 0 ? out.slope / out.standard_error : 0;
  out.planes = static_cast<int>(n);
  out.d_min_m = *std::min_element(d_C_m.begin(), d_C_m.end());
  out.d_max_m = *std::max_element(d_C_m.begin(), d_C_m.end());
  return out;
}

PlaneDistanceSlope BatchProblem::DistanceSlope(const State& s, const std::vector<TrajectoryNode>& nodes) const {
  std::vector<std::pair<int, size_t>> order;  // (scan node, block)
  for (size_t b = 0; b < plane_blocks_.size(); ++b) {
    order.emplace_back(obs_.planes[plane_of_block_[b]].scan_node, b);
  }
  std::sort(order.begin(), order.end());
  std::vector<double> d_C, r_p, weight;
  for (const auto& [node, b] : order) {
    const PlanePairObservation& pp = obs_.planes[plane_of_block_[b]];
    const Vec4 e = CameraLidarPlaneResidual(
        pp.plane_L, pp.plane_C, ScanShift(nodes[pp.scan_node]).At(s.NodePose(pp.scan_node), s.dt_I_L),
        FrameShift(d_, nodes[pp.frame_node]).At(s.NodePose(pp.frame_node), s.dt_I_C), s.L(), s.C());
    double norm = 0, w = 1;
    if (!WhitenedBlock(plane_blocks_[b], &norm, &w)) continue;
    if (!std::isfinite(e(3)) || !std::isfinite(pp.plane_C.d)) continue;
    d_C.push_back(pp.plane_C.d);
    r_p.push_back(e(3));
    weight.push_back(w);
  }
  return FitPlaneDistanceSlope(d_C, r_p, weight, o_.max_correlation_lag);
}

ResidualBias BatchProblem::WhitenedBias(const std::vector<ceres::ResidualBlockId>& blocks) const {
  ResidualBias out;
  if (blocks.empty()) return out;
  const int rows = problem_->GetCostFunctionForResidualBlock(blocks.front())->num_residuals();
  out.rows = rows;
  std::vector<double> r;
  if (!WhitenedResiduals(blocks, &r) || r.size() != blocks.size() * rows) return out;
  std::vector<double> weight(blocks.size(), 1.0);
  Eigen::VectorXd sum_wr = Eigen::VectorXd::Zero(rows);
  double sum_w = 0, sum_w2 = 0;
  for (size_t b = 0; b < blocks.size(); ++b) {
    const Eigen::Map<const Eigen::VectorXd> rb(&r[b * rows], rows);
    double w = 1;
    if (const ceres::LossFunction* loss = problem_->GetLossFunctionForResidualBlock(blocks[b])) {
      double rho[3];
      loss->Evaluate(rb.squaredNorm(), rho);
      w = rho[1];
    }
    weight[b] = w;
    sum_wr += w * rb;
    sum_w += w;
    sum_w2 += w * w;
  }
  out.observations = static_cast<int>(blocks.size());
  if (!(sum_w2 > 0) || !(sum_w > 0)) return out;
  const Eigen::VectorXd m = sum_wr / sum_w;
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(rows, rows);
  for (size_t b = 0; b < blocks.size(); ++b) {
    const Eigen::VectorXd e = Eigen::Map<const Eigen::VectorXd>(&r[b * rows], rows) - m;
    S += weight[b] / sum_w * e * e.transpose();
  }
  // n_eff m^T S^-1 m over the directions the residuals span (a row the
  // planes give no spread, such as r_R's along-normal part, drops out).
  const double n_eff = sum_w * sum_w / sum_w2;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
  const double top = es.eigenvalues().maxCoeff();
  if (!(top > 0)) return out;
  double t2 = 0;
  int dof = 0;
  for (int k = 0; k < rows; ++k) {
    if (!(es.eigenvalues()(k) > 1e-9 * top)) continue;
    t2 += n_eff * std::pow(es.eigenvectors().col(k).dot(m), 2) / es.eigenvalues()(k);
    ++dof;
  }
  // The chi-square(dof) deviate as a one-sided normal one (Wilson-Hilferty).
  const double v = 2.0 / (9.0 * dof);
  out.chi2 = t2;
  out.dof = dof;
  out.z = (std::cbrt(t2 / dof) - (1.0 - v)) / std::sqrt(v);
  for (int j = 0; j < rows; ++j) {
    if (!(S(j, j) > 1e-9 * top)) continue;
    const double zj = m(j) * std::sqrt(n_eff / S(j, j));
    if (out.row < 0 || std::abs(zj) > std::abs(out.row_z)) {
      out.row = j;
      out.row_z = zj;
      out.mean = m(j);
    }
  }
  return out;
}

void BatchProblem::Whitened(ResidualRms* r) const {
  r->whitened_corner = WhitenedRms(corner_blocks_);
  r->whitened_pose = WhitenedRms(pose_blocks_);
  r->whitened_plane = WhitenedRms(plane_blocks_);
  r->bias_corner = WhitenedBias(corner_blocks_);
  r->bias_pose = WhitenedBias(pose_blocks_);
  r->bias_plane = WhitenedBias(plane_blocks_);
}

}  // namespace lvicalib
