#include "lvicalib/calib/batch_refinement.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <map>
#include <optional>
#include <thread>
#include <utility>

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/normal_prior.h>
#include <ceres/sphere_manifold.h>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>

#include "factors/bias_random_walk_factor.h"
#include "factors/camera_imu_reprojection_factor.h"
#include "factors/camera_lidar_plane_factor.h"
#include "factors/extrinsic_prior_factor.h"
#include "factors/imu_preintegration_factor.h"
#include "factors/lidar_imu_pose_factor.h"
#include "factors/right_quaternion_manifold.h"
#include "lvicalib/imu_integration.h"
#include "lvicalib/logging.h"
#include "lvicalib/progress.h"
#include "lvicalib/residuals/camera_imu_reprojection.h"
#include "lvicalib/residuals/lidar_imu_pose.h"
#include "lvicalib/residuals/time_offset.h"

namespace lvicalib {
namespace {

constexpr double kDeg = M_PI / 180.0;

using Vec9 = Eigen::Matrix<double, 9, 1>;

// How far before the first node the smoothed trajectory reaches, ns: four
// times BatchOptions' default bound on the offsets' move (5 ms), so a sweep
// placed at the first node still deskews after its offset moved earlier.
constexpr int64_t kExtrapolateBeforeFirstNodeNs = 20000000;

struct Observations {
  int first_scan_node = -1;
  std::vector<ScanPoseObservation> scans;
  std::vector<PlanePairObservation> planes;
};

ceres::LossFunction* MakeLoss(const std::string& kind, double scale) {
  if (kind == "huber") return new ceres::HuberLoss(scale);
  if (kind == "cauchy") return new ceres::CauchyLoss(scale);
  return nullptr;
}

// The state of the problem: one block per node and the shared blocks.
struct State {
  std::vector<std::array<double, 7>> pose;
  std::vector<std::array<double, 9>> vb;
  std::array<double, 7> T_I_C, T_I_L;
  std::array<double, 3> g;
  double dt_I_C = 0, dt_I_L = 0;  // s, t_I = t_S + dt_I_S

  void From(const std::vector<TrajectoryNode>& nodes, const Pose& C, const Pose& L, const Vec3& g_W, double dt_C,
            double dt_L) {
    dt_I_C = dt_C;
    dt_I_L = dt_L;
    pose.resize(nodes.size());
    vb.resize(nodes.size());
    for (size_t k = 0; k < nodes.size(); ++k) {
      PoseToBlock(nodes[k].T_W_I, pose[k].data());
      Eigen::Map<Vec9> v(vb[k].data());
      v << nodes[k].v_W, nodes[k].b_g, nodes[k].b_a;
    }
    PoseToBlock(C, T_I_C.data());
    PoseToBlock(L, T_I_L.data());
    Eigen::Map<Vec3>{g.data()} = g_W;
  }
  Pose NodePose(size_t k) const { return PoseFromBlock(pose[k].data()); }
  Vec3 V(size_t k) const { return Eigen::Map<const Vec3>(vb[k].data()); }
  Vec3 Bg(size_t k) const { return Eigen::Map<const Vec3>(vb[k].data() + 3); }
  Vec3 Ba(size_t k) const { return Eigen::Map<const Vec3>(vb[k].data() + 6); }
  Pose C() const { return PoseFromBlock(T_I_C.data()); }
  Pose L() const { return PoseFromBlock(T_I_L.data()); }
  Vec3 G() const { return Eigen::Map<const Vec3>(g.data()); }
};

// How a node's pose moves with a clock offset (residuals/time_offset.h):
// it was placed at the sensor's stamp plus dt0 = t_ns - stamp.
ClockShift ShiftOf(const TrajectoryNode& n, int64_t stamp_ns) {
  return ClockShift{ImuRate{n.omega_I, n.v_W}, NsToSeconds(n.t_ns - stamp_ns)};
}
ClockShift FrameShift(const CalibrationData& d, const TrajectoryNode& n) {
  return ShiftOf(n, d.frames[n.frame]->stamp_ns);
}
ClockShift ScanShift(const TrajectoryNode& n) { return ShiftOf(n, n.scan_stamp_ns >= 0 ? n.scan_stamp_ns : n.t_ns); }

// The smoothed trajectory at IMU rate: from each node, its state integrated
// to the next node with its biases.
StatusOr<PoseTrajectory> SmoothedTrajectory(const State& s, const std::vector<TrajectoryNode>& nodes,
                                            const std::vector<ImuSample>& imu) {
  std::vector<StampedPose> poses;
  // A short stretch before the first node, at its rate: a sweep placed there
  // with an offset that has since moved earlier still deskews (first order,
  // residuals/time_offset.h; the offsets move by a few ms at most after the
  // initialisation).
  const int64_t kBefore = kExtrapolateBeforeFirstNodeNs;
  if (!nodes.empty()) {
    const ClockShift back{ImuRate{nodes[0].omega_I, s.V(0)}, 0.0};
    poses.push_back({nodes[0].t_ns - kBefore, back.At(s.NodePose(0), -NsToSeconds(kBefore))});
  }
  size_t j = 0;
  for (size_t k = 0; k < nodes.size(); ++k) {
    const int64_t t0 = nodes[k].t_ns;
    poses.push_back({t0, s.NodePose(k)});
    const int64_t t1 = k + 1 < nodes.size() ? nodes[k + 1].t_ns : imu.back().t_ns;
    NavState x{s.NodePose(k), s.V(k)};
    while (j + 1 < imu.size() && imu[j + 1].t_ns <= t0) ++j;
    ImuSample a = imu[j];
    if (a.t_ns < t0 && j + 1 < imu.size()) a = InterpolateImu(a, imu[j + 1], t0);
    for (size_t i = j + 1; i < imu.size() && imu[i].t_ns < t1; ++i) {
      if (imu[i].t_ns <= a.t_ns) continue;
      x = IntegrateImu(x, a, imu[i], s.G(), s.Bg(k), s.Ba(k));
      a = imu[i];
      poses.push_back({a.t_ns, x.T_W_I});
    }
  }
  return PoseTrajectory::Create(std::move(poses));
}

// Rewrites scan poses against the first sweep (z = T_L1_Lk, in time order)
// as poses against the previous one (BatchOptions::scan_pose_reference).
void ReferToPreviousSweep(Observations* obs) {
  int reference_node = obs->first_scan_node;
  Pose z_T_L1_Lref;  // the first sweep: identity, without error
  Mat6 reference_covariance = Mat6::Zero();
  for (ScanPoseObservation& m : obs->scans) {
    const RelativeScanPose rel = RelativeScanPoseBetween(z_T_L1_Lref, reference_covariance, m.T_Lref_Lk, m.covariance);
    z_T_L1_Lref = m.T_Lref_Lk;
    reference_covariance = m.covariance;
    m.reference_node = std::exchange(reference_node, m.node);
    m.T_Lref_Lk = rel.z_T_La_Lk;
    m.covariance = rel.covariance;
  }
}

// Re-deskews and re-matches every sweep with the smoothed trajectory and
// T_I_L, and re-extracts the board planes, onto the existing nodes.
//
// What a sweep needs from the trajectory alone (deskew, filter, board plane)
// runs on `threads` threads over a few sweeps at a time; the matches, which
// build the map sweep by sweep, then run in time order. Each sweep's work
// does not depend on the others', so the result is the same at every thread
// count.
StatusOr<Observations> Rematch(const CalibrationData& d, CalibrationMode mode, const State& s,
                               const std::vector<TrajectoryNode>& nodes, int first_scan_node,
                               const FilterRunOptions& fo, double scan_noise_scale, int threads, bool progress_on) {
  auto traj = SmoothedTrajectory(s, nodes, *d.imu);
  if (!traj.ok()) return traj.status();
  Observations out;
  std::optional<ScanToMapMatcher> matcher;
  const Pose T_I_L = s.L();
  // Sweeps by their LiDAR stamps onto the nodes the filter placed them at.
  std::map<int64_t, int> node_of_stamp;
  for (size_t k = 0; k < nodes.size(); ++k) {
    if (nodes[k].scan_stamp_ns >= 0) node_of_stamp[nodes[k].scan_stamp_ns] = static_cast<int>(k);
  }
  const int64_t dt_L = SecondsToNs(s.dt_I_L), dt_C = SecondsToNs(s.dt_I_C);
  struct Prepared {
    bool usable = false;
    int node = -1;
    int64_t stamp_ns = 0;      ///< the LiDAR's own
    Pose T_W_Ik;
    std::optional<ScanMatcherOptions> matcher;  ///< for its density: the first sweep's only (the matcher's)
    PointsL points;            ///< deskewed and filtered
    int partner = -1;          ///< the node of the next image (joint mode)
    bool has_plane = false;
    PlanePairObservation plane;
  };
  auto prepare = [&](LidarScan& scan, Prepared* p) {
    if (scan.points.empty()) return;
    auto it = node_of_stamp.find(scan.stamp_ns);
    if (it == node_of_stamp.end() || it->second < first_scan_node) return;
    p->node = it->second;
    p->stamp_ns = scan.stamp_ns;
    scan.stamp_ns += dt_L;  // deskewed into the frame at the current offset
    if (!DeskewScan(*traj, T_I_L, &scan).ok()) return;
    p->usable = true;
    p->T_W_Ik = ScanShift(nodes[p->node]).At(s.NodePose(p->node), s.dt_I_L);
    if (p->node == first_scan_node) p->matcher = MatcherOptionsFor(scan, d.MatcherBase());
    p->points = FilterScan(scan, d.scan_filter);
    if (mode != CalibrationMode::kJoint) return;
    for (size_t k = p->node + 1; k < nodes.size(); ++k) {
      if (nodes[k].frame >= 0) {
        p->partner = static_cast<int>(k);
        break;
      }
    }
    p->has_plane = p->partner >= 0 && FindSweepBoardPlane(d, fo, scan, p->T_W_Ik, T_I_L, dt_C, &p->plane);
  };
  auto consume = [&](const Prepared& p) {
    if (!p.usable) return;
    if (out.first_scan_node < 0 && p.node != first_scan_node) return;
    std::optional<Pose> predicted;
    if (out.first_scan_node >= 0) {
      const Pose T_W_I1 = ScanShift(nodes[first_scan_node]).At(s.NodePose(first_scan_node), s.dt_I_L);
      predicted = T_I_L.Inverse() * T_W_I1.Inverse() * p.T_W_Ik * T_I_L;
    }
    if (!matcher) matcher.emplace(*p.matcher);  // p is the first sweep's (above)
    const ScanMatch m = matcher->Add(p.stamp_ns, p.points, predicted);
    if (out.first_scan_node < 0) {
      if (!m.accepted) return;
      out.first_scan_node = p.node;
    } else if (m.accepted) {
      out.scans.push_back(
          {out.first_scan_node, p.node, m.T_L1_Lk, scan_noise_scale * ScanCovariance(m.information, fo)});
    }
    if (!p.has_plane) return;
    PlanePairObservation pp = p.plane;
    pp.scan_node = p.node;
    pp.frame_node = p.partner;
    const CameraFrame& f = *d.frames[nodes[p.partner].frame];
    pp.plane_C = {f.n_C, f.d_C};
    pp.covariance_C = CameraPlaneNoise(f, d.board_extent ? &*d.board_extent : nullptr, fo);
    out.planes.push_back(pp);
  };
  // A few sweeps per thread at a time: enough to keep the threads busy,
  // few enough to hold (an Ouster-128 sweep is about 3 MB).
  const size_t batch_size = 4 * static_cast<size_t>(std::max(1, threads));
  std::vector<LidarScan> batch;
  auto run_batch = [&] {
    std::vector<Prepared> prepared(batch.size());
    const int n = static_cast<int>(batch.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(std::max(1, threads))
    for (int i = 0; i < n; ++i) prepare(batch[i], &prepared[i]);
    for (const Prepared& p : prepared) consume(p);
    batch.clear();
  };
  LVICALIB_RETURN_IF_ERROR(d.ForEachSweep("re-matching sweeps", progress_on, [&](LidarScan&& scan) {
    batch.push_back(std::move(scan));
    if (batch.size() >= batch_size) run_batch();
  }));
  run_batch();
  return out;
}

// Rotation angle (deg) and translation distance (m) between two poses.
std::pair<double, double> ErrorOfPoses(const Pose& a, const Pose& b) {
  return {AngleBetween(a.q, b.q) / kDeg, (a.t - b.t).norm()};
}

const char* DofName(int i) {
  static const char* kNames[6] = {"rotation about x", "rotation about y", "rotation about z",
                                  "translation along x", "translation along y", "translation along z"};
  return kNames[i];
}

class BatchProblem {
 public:
  BatchProblem(const CalibrationData& d, CalibrationMode mode, const BatchOptions& o, const FilterRunOptions& fo)
      : d_(d), mode_(mode), o_(o), fo_(fo) {}

  Status Preintegrate(const std::vector<TrajectoryNode>& nodes, const State& s) {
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

  int Reintegrate(const State& s) {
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

  // Builds the problem over `s` (which must outlive it).
  Status Build(State* s, const std::vector<TrajectoryNode>& nodes, const Observations& obs) {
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
    }
    if (cam) {
      for (size_t k = 0; k < nodes.size(); ++k) {
        if (nodes[k].frame < 0) continue;
        const CameraFrame& f = *d_.frames[nodes[k].frame];
        const Pose T_W_I = FrameShift(d_, nodes[k]).At(s->NodePose(k), s->dt_I_C);
        for (size_t i = 0; i < f.corners_px.size() && i < d_.corners_B.size(); ++i) {
          // A corner the lens model cannot project at the initial state
          // (behind the camera, or past a strong distortion's valid radius)
          // would fail the whole solve at its start: it is left out.
          Eigen::Vector2d r0;
          if (!CameraImuReprojectionResidual(*d_.camera, d_.corners_B[i], f.corners_px[i], T_W_I, s->C(), &r0)) {
            ++corners_left_out_;
            continue;
          }
          data_blocks_.push_back(P.AddResidualBlock(
              new CameraImuReprojectionFactor(d_.camera, d_.corners_B[i], f.corners_px[i], fo_.pixel_sigma,
                                              FrameShift(d_, nodes[k])),
              MakeLoss(o_.loss, o_.loss_scale_px / fo_.pixel_sigma), s->pose[k].data(), s->T_I_C.data(),
              &s->dt_I_C));
          corner_blocks_.push_back(data_blocks_.back());
        }
      }
    }
    if (lidar) {
      for (const auto& m : obs.scans) {
        if (m.reference_node == m.node) continue;  // one pose block twice (closer than a node gap)
        auto f = std::make_unique<LidarImuPoseFactor>(m.T_Lref_Lk, pose_noise_scale_ * m.covariance,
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
      }
    }
    if (mode_ == CalibrationMode::kJoint) {
      for (const auto& pp : obs.planes) {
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

  ceres::Solver::Summary Solve() {
    ceres::Solver::Options so;
    so.linear_solver_type =
        o_.linear_solver == "sparse_schur" ? ceres::SPARSE_SCHUR : ceres::SPARSE_NORMAL_CHOLESKY;
    so.num_threads = Threads();
    so.max_num_iterations = o_.max_iterations;
    so.function_tolerance = 1e-9;
    so.parameter_tolerance = 1e-10;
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

  int Threads() const {
    return o_.threads > 0 ? o_.threads : std::max(1u, std::thread::hardware_concurrency());
  }

  // The problem's parameter blocks other than the extrinsics, in the State's
  // order: nodes (pose, then velocity and biases), gravity, clock offsets.
  // Never Problem::GetParameterBlocks, which lists them by memory address:
  // the columns' order, and so the factorisation's ordering and rounding,
  // would change from run to run with where the allocator put the blocks.
  std::vector<double*> NuisanceBlocks(State* s) const {
    std::vector<double*> out;
    for (size_t k = 0; k < s->pose.size(); ++k) {
      for (double* b : {s->pose[k].data(), s->vb[k].data()}) {
        if (problem_->HasParameterBlock(b)) out.push_back(b);
      }
    }
    for (double* b : {s->g.data(), &s->dt_I_C, &s->dt_I_L}) {
      if (problem_->HasParameterBlock(b)) out.push_back(b);
    }
    return out;
  }

  // The Jacobian of `residual_blocks` (all when empty) in the columns of
  // `order` (manifold tangents), robust losses applied, as Eigen's sparse.
  bool SparseJacobian(const std::vector<double*>& order, const std::vector<ceres::ResidualBlockId>& residual_blocks,
                      Eigen::SparseMatrix<double>* J) const {
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = order;
    eo.residual_blocks = residual_blocks;
    eo.num_threads = Threads();
    ceres::CRSMatrix crs;
    if (!problem_->Evaluate(eo, nullptr, nullptr, nullptr, &crs)) return false;
    std::vector<Eigen::Triplet<double>> trips;
    trips.reserve(crs.values.size());
    for (int r = 0; r < crs.num_rows; ++r) {
      for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) trips.emplace_back(r, crs.cols[k], crs.values[k]);
    }
    J->resize(crs.num_rows, crs.num_cols);
    J->setFromTriplets(trips.begin(), trips.end());
    return true;
  }

  // The covariance's blocks in the 14-vector's order [dT_I_C; dT_I_L;
  // d dt_I_C; d dt_I_L], with their offsets and sizes: those of the mode, a
  // constant offset left out.
  struct Slot {
    double* block;
    int offset, size;
  };
  std::vector<Slot> Slots(State* s) const {
    const bool cam = UsesCamera(mode_), lidar = UsesLidar(mode_);
    std::vector<Slot> slots;
    if (cam) slots.push_back({s->T_I_C.data(), 0, 6});
    if (lidar) slots.push_back({s->T_I_L.data(), 6, 6});
    if (cam && !problem_->IsParameterBlockConstant(&s->dt_I_C)) slots.push_back({&s->dt_I_C, 12, 1});
    if (lidar && !problem_->IsParameterBlockConstant(&s->dt_I_L)) slots.push_back({&s->dt_I_L, 13, 1});
    return slots;
  }
  // The slots' covariance M (in slot order) placed into the 14x14.
  static void ScatterSlots(const std::vector<Slot>& slots, const Eigen::MatrixXd& M, Mat14* out) {
    out->setZero();
    for (size_t i = 0, ri = 0; i < slots.size(); ri += slots[i].size, ++i) {
      for (size_t j = 0, rj = 0; j < slots.size(); rj += slots[j].size, ++j) {
        out->block(slots[i].offset, slots[j].offset, slots[i].size, slots[j].size) =
            M.block(ri, rj, slots[i].size, slots[j].size);
      }
    }
  }

  // The extrinsic and clock-offset blocks of the covariance, and the
  // extrinsics' weak directions, from one Jacobian of the data.
  //
  // The data's information J^T J (robust losses applied) is reduced by its
  // Schur complement onto the slots [dT_I_C; dT_I_L; d dt_I_C; d dt_I_L]
  // (those of the mode; a constant block has none): S = H_ss - H_sn H_nn^-1
  // H_ns, with Eigen's simplicial LDLT of the trajectory block (nodes,
  // gravity), both factorisations checked. The priors touch only the slots,
  // so the whole problem's marginal information is S + H_prior, and the
  // covariance its inverse: what ceres::Covariance computes, which this
  // replaces because it orders the blocks by memory address and its result
  // changed in the last digits from run to run (--check-covariance compares
  // the two: 3.9e-8 sigma_i sigma_j on the short suite, 1.1e-9 on the
  // default suite). The weak directions come from the data alone: S reduced
  // onto the extrinsics (the offsets marginalised), in units of the
  // thresholds.
  struct Marginals {
    bool covariance_ok = false;
    std::string failure;  ///< why covariance_ok is false
    Mat14 covariance = Mat14::Zero();
    std::vector<std::string> weak_directions;
  };
  Marginals ComputeMarginals(State* s) const {
    Marginals m;
    const bool cam = UsesCamera(mode_), lidar = UsesLidar(mode_);
    const std::vector<Slot> slots = Slots(s);
    const int n_ext = 6 * ((cam ? 1 : 0) + (lidar ? 1 : 0));
    auto is_slot = [&](const double* b) {
      return std::any_of(slots.begin(), slots.end(), [&](const Slot& sl) { return sl.block == b; });
    };
    std::vector<double*> order;
    for (double* b : NuisanceBlocks(s)) {
      if (!is_slot(b) && !problem_->IsParameterBlockConstant(b)) order.push_back(b);
    }
    if (cam != lidar) {
      // The other sensor's extrinsic, unused in an individual mode, if present.
      double* other = cam ? s->T_I_L.data() : s->T_I_C.data();
      if (problem_->HasParameterBlock(other) && !problem_->IsParameterBlockConstant(other)) order.push_back(other);
    }
    std::vector<double*> slot_blocks;
    int ns = 0;
    for (const Slot& sl : slots) {
      order.push_back(sl.block);
      slot_blocks.push_back(sl.block);
      ns += sl.size;
    }
    Eigen::SparseMatrix<double> J;
    if (!SparseJacobian(order, data_blocks_, &J)) {
      m.failure = "the Jacobian could not be evaluated";
      m.weak_directions = {m.failure};
      return m;
    }
    const Eigen::SparseMatrix<double> H = J.transpose() * J;
    const int nn = static_cast<int>(H.cols()) - ns;
    Eigen::SparseMatrix<double> Hnn = H.topLeftCorner(nn, nn);
    const Eigen::MatrixXd Hns = Eigen::MatrixXd(H.topRightCorner(nn, ns));
    const Eigen::MatrixXd Hss = Eigen::MatrixXd(H.bottomRightCorner(ns, ns));
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(Hnn);
    bool nuisance_ok = ldlt.info() == Eigen::Success && ldlt.vectorD().minCoeff() > 0;
    if (!nuisance_ok) {
      // An unobservable nuisance direction: no covariance. For the weak
      // directions only, H_nn gets 1e-12 of its largest diagonal, so that it
      // shows as an unbounded extrinsic direction.
      m.failure = "the trajectory's information (nodes, velocities, biases, gravity) is not positive definite";
      double max_diag = 0;
      for (int i = 0; i < nn; ++i) max_diag = std::max(max_diag, Hnn.coeff(i, i));
      for (int i = 0; i < nn; ++i) Hnn.coeffRef(i, i) += 1e-12 * max_diag + 1e-12;
      ldlt.compute(Hnn);
      if (ldlt.info() != Eigen::Success) {
        m.weak_directions = {m.failure};
        return m;
      }
    }
    Eigen::MatrixXd S = Hss - Hns.transpose() * ldlt.solve(Hns);
    S = 0.5 * (S + S.transpose());

    // The weak directions: the data's information on the extrinsics alone.
    {
      Eigen::MatrixXd See = S.topLeftCorner(n_ext, n_ext);
      const int nd = ns - n_ext;
      if (nd > 0) {
        Eigen::MatrixXd Sdd = S.bottomRightCorner(nd, nd);
        // The same relative 1e-12 as H_nn's fallback, so that an offset the
        // data do not fix marginalises to nothing instead of to a NaN.
        Sdd.diagonal().array() += 1e-12 * Sdd.diagonal().maxCoeff() + 1e-30;
        See -= S.topRightCorner(n_ext, nd) * Sdd.ldlt().solve(S.bottomLeftCorner(nd, n_ext));
      }
      m.weak_directions = WeakDirectionsOf(See, cam);
    }

    // The covariance: the whole problem's marginal information, with the priors.
    if (!nuisance_ok) return m;
    if (!prior_blocks_.empty()) {
      Eigen::SparseMatrix<double> Jp;
      if (!SparseJacobian(slot_blocks, prior_blocks_, &Jp)) {
        m.failure = "the priors' Jacobian could not be evaluated";
        return m;
      }
      S += Eigen::MatrixXd(Jp.transpose() * Jp);
    }
    const Eigen::LDLT<Eigen::MatrixXd> s_ldlt(S);
    if (s_ldlt.info() != Eigen::Success || !(s_ldlt.vectorD().minCoeff() > 0)) {
      m.failure = "the extrinsics' marginal information is not positive definite (an unobservable extrinsic or "
                  "offset direction)";
      return m;
    }
    Eigen::MatrixXd M = s_ldlt.solve(Eigen::MatrixXd::Identity(ns, ns));
    M = 0.5 * (M + M.transpose());
    ScatterSlots(slots, M, &m.covariance);
    if (!m.covariance.allFinite()) {
      m.failure = "the covariance is not finite";
      return m;
    }
    m.covariance_ok = true;
    return m;
  }

  // ceres::Covariance with SuiteSparseQR, for BatchOptions::check_covariance.
  bool CeresCovariance(State* s, Mat14* out) {
    ceres::Covariance::Options co;
    co.num_threads = Threads();
    co.algorithm_type = ceres::SPARSE_QR;
    ceres::Covariance cov(co);
    const std::vector<Slot> slots = Slots(s);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (size_t i = 0; i < slots.size(); ++i)
      for (size_t j = i; j < slots.size(); ++j) pairs.push_back({slots[i].block, slots[j].block});
    if (!cov.Compute(pairs, problem_.get())) return false;
    out->setZero();
    std::vector<const double*> list;
    int n = 0;
    for (const Slot& sl : slots) {
      list.push_back(sl.block);
      n += sl.size;
    }
    std::vector<double> b(n * n);
    if (!cov.GetCovarianceMatrixInTangentSpace(list, b.data())) return false;
    const Eigen::MatrixXd M =
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(b.data(), n, n);
    ScatterSlots(slots, M, out);
    return out->allFinite();
  }

  // The directions of the extrinsics whose 1-sigma from the data's
  // information S (radians, metres) exceeds the thresholds.
  std::vector<std::string> WeakDirectionsOf(const Eigen::MatrixXd& S, bool cam) const {
    const int ne = static_cast<int>(S.rows());
    // In units of the thresholds: a direction is weak when its sigma there exceeds 1.
    Eigen::VectorXd D(ne);
    for (int i = 0; i < ne; ++i) D(i) = (i % 6) < 3 ? o_.weak_rotation_deg * kDeg : o_.weak_translation_m;
    const Eigen::MatrixXd Ss = D.asDiagonal() * S * D.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Ss + Ss.transpose()));
    std::vector<std::string> weak;
    for (int i = 0; i < ne; ++i) {
      const double lambda = es.eigenvalues()(i);
      if (lambda >= 1.0) continue;
      const Eigen::VectorXd v = es.eigenvectors().col(i);
      int dom = 0;
      v.cwiseAbs().maxCoeff(&dom);
      const bool is_C = cam && dom < 6;
      const std::string name = std::string(is_C ? "T_I_C " : "T_I_L ") + DofName(dom % 6) +
                               ((dom % 6) < 3 ? (is_C ? " of C" : " of L") : " of I");
      const double sigma = lambda > 0 ? 1.0 / std::sqrt(lambda) : INFINITY;
      char buf[256];
      std::snprintf(buf, sizeof(buf), "%s: 1-sigma from the data %s the %s threshold (share %.0f%%)", name.c_str(),
                    std::isfinite(sigma) ? (std::to_string(sigma) + " x").c_str() : "unbounded,",
                    (dom % 6) < 3 ? (std::to_string(o_.weak_rotation_deg) + " deg").c_str()
                                  : (std::to_string(o_.weak_translation_m) + " m").c_str(),
                    100.0 * v(dom) * v(dom));
      weak.push_back(buf);
    }
    return weak;
  }

  ResidualRms Rms(const State& s, const std::vector<TrajectoryNode>& nodes, const Observations& obs) const {
    ResidualRms r;
    double px = 0, rot = 0, tr = 0, ang = 0, dist = 0;
    int npx = 0;
    if (UsesCamera(mode_)) {
      for (size_t k = 0; k < nodes.size(); ++k) {
        if (nodes[k].frame < 0) continue;
        const CameraFrame& f = *d_.frames[nodes[k].frame];
        const Pose T_W_I = FrameShift(d_, nodes[k]).At(s.NodePose(k), s.dt_I_C);
        for (size_t i = 0; i < f.corners_px.size() && i < d_.corners_B.size(); ++i) {
          Eigen::Vector2d e;
          if (CameraImuReprojectionResidual(*d_.camera, d_.corners_B[i], f.corners_px[i], T_W_I, s.C(), &e)) {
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
      r.pose_rotation_deg = std::sqrt(rot / obs.scans.size()) / kDeg;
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
      r.plane_angle_deg = std::sqrt(ang / obs.planes.size()) / kDeg;
      r.plane_distance_m = std::sqrt(dist / obs.planes.size());
    }
    return r;
  }

  // Whitened residual RMS of a family's blocks, without the robust loss.
  double WhitenedRms(const std::vector<ceres::ResidualBlockId>& blocks) const {
    if (blocks.empty()) return 0;
    ceres::Problem::EvaluateOptions eo;
    eo.residual_blocks = blocks;
    eo.apply_loss_function = false;
    eo.num_threads = Threads();
    std::vector<double> r;
    if (!problem_->Evaluate(eo, nullptr, &r, nullptr, nullptr) || r.empty()) return 0;
    double sum = 0;
    for (double v : r) sum += v * v;
    return std::sqrt(sum / r.size());
  }
  double ImuWhitenedRms() const { return WhitenedRms(imu_blocks_); }
  /// The variance inflation 1 + 2 sum_k rho_k of a family's whitened
  /// residuals in time order (`rows` per block), rho_k the lag-k
  /// autocorrelation averaged over the rows, summed while positive (at most
  /// max_lag): N correlated residuals carry the information of N / that
  /// many independent ones. 1 when they are white.
  double CorrelationInflation(const std::vector<ceres::ResidualBlockId>& blocks, int rows, int max_lag) const {
    if (blocks.size() < 10) return 1.0;
    ceres::Problem::EvaluateOptions eo;
    eo.residual_blocks = blocks;
    eo.apply_loss_function = false;
    eo.num_threads = Threads();
    std::vector<double> r;
    if (!problem_->Evaluate(eo, nullptr, &r, nullptr, nullptr) || r.size() != blocks.size() * rows) return 1.0;
    const int n = static_cast<int>(blocks.size());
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
  void Whitened(ResidualRms* r) const {
    r->whitened_corner = WhitenedRms(corner_blocks_);
    r->whitened_pose = WhitenedRms(pose_blocks_);
    r->whitened_plane = WhitenedRms(plane_blocks_);
  }

  int residual_blocks() const { return problem_->NumResidualBlocks(); }
  int parameters() const { return problem_->NumParameters(); }

 private:
  const CalibrationData& d_;
  CalibrationMode mode_;
  const BatchOptions& o_;
  const FilterRunOptions& fo_;
  PoseManifold pose_manifold_;
  ceres::SphereManifold<3> sphere_;
  std::vector<std::unique_ptr<ImuPreintegration>> pre_;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<ceres::ResidualBlockId> data_blocks_;
  std::vector<ceres::ResidualBlockId> prior_blocks_;  ///< extrinsic and clock-offset priors (slots only)
  std::vector<ceres::ResidualBlockId> corner_blocks_, pose_blocks_, plane_blocks_, imu_blocks_;
 public:
  int corners_left_out_ = 0;
  /// Scan-pose and plane factors left out because their covariance could not
  /// be factorised (SqrtInformation), and the first reason.
  int numerically_dropped_ = 0;
  std::string first_drop_;
  /// Variance scales on the scan poses (on top of the filter's) and the
  /// planes (BatchOptions::estimate_family_noise).
  double pose_noise_scale_ = 1.0, plane_noise_scale_ = 1.0;
  const std::vector<ceres::ResidualBlockId>& pose_blocks() const { return pose_blocks_; }
  double dt_I_C_placed_ = 0, dt_I_L_placed_ = 0;  // the filter's final offsets
};

}  // namespace

StatusOr<BatchSolution> RefineBatch(const CalibrationData& d, CalibrationMode mode, const FilterSolution& filter,
                                    const FilterRunOptions& fo, const BatchOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (filter.nodes.size() < 3) return Status::Error("the batch needs at least 3 nodes from the filter");
  if (o.linear_solver != "sparse_normal_cholesky" && o.linear_solver != "sparse_schur") {
    return Status::Error("solver.linear_solver should be sparse_normal_cholesky or sparse_schur, but is '" +
                         o.linear_solver + "'");
  }
  if (o.loss != "huber" && o.loss != "cauchy" && o.loss != "none") {
    return Status::Error("solver.loss should be huber, cauchy or none, but is '" + o.loss + "'");
  }
  if (UsesLidar(mode) && filter.first_scan_node < 0) return Status::Error("the filter matched no sweep");
  BatchSolution out;
  out.mode = mode;
  out.linear_solver = o.linear_solver;
  std::vector<TrajectoryNode> nodes = filter.nodes;
  State s;
  s.From(nodes, filter.T_I_C, filter.T_I_L, filter.g_W, filter.dt_I_C_s, filter.dt_I_L_s);
  Observations obs{filter.first_scan_node, filter.scan_poses, filter.plane_pairs};
  const bool against_previous = o.scan_pose_reference == ScanPoseReference::kPreviousScan;
  if (against_previous) ReferToPreviousSweep(&obs);
  BatchProblem bp(d, mode, o, fo);
  bp.dt_I_C_placed_ = filter.dt_I_C_s;
  bp.dt_I_L_placed_ = filter.dt_I_L_s;
  LVICALIB_RETURN_IF_ERROR(bp.Preintegrate(nodes, s));
  const int outer = UsesLidar(mode) ? std::max(1, o.max_outer_iterations) : 1;
  bool last_pass = false;
  for (int it = 0; it < outer + 1; ++it) {
    if (it == outer && !last_pass) break;
    double rematch_s = 0;
    if (it > 0 && !last_pass) {
      const auto r0 = std::chrono::steady_clock::now();
      auto re = Rematch(d, mode, s, nodes, obs.first_scan_node, fo, filter.scan_noise_scale, bp.Threads(), o.progress);
      if (!re.ok()) return re.status();
      if (re->first_scan_node != obs.first_scan_node) {
        LOG(WARNING) << "the first sweep did not match again; keeping the previous observations";
      } else {
        obs = std::move(re).value();
        if (against_previous) ReferToPreviousSweep(&obs);
      }
      rematch_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
    }
    const int reint = bp.Reintegrate(s);
    if (reint > 0) LOG(INFO) << "re-integrated " << reint << " preintegrations (bias moved)";
    const Pose C0 = s.C(), L0 = s.L();
    const double dtC0 = s.dt_I_C, dtL0 = s.dt_I_L;
    const auto t0 = std::chrono::steady_clock::now();
    bp.corners_left_out_ = 0;
    bp.numerically_dropped_ = 0;
    LVICALIB_RETURN_IF_ERROR(bp.Build(&s, nodes, obs).WithContext("batch (" + CalibrationModeName(mode) + ")"));
    if (bp.corners_left_out_ > 0) {
      LOG(WARNING) << "batch (" << CalibrationModeName(mode) << "): " << bp.corners_left_out_
                   << " corners cannot be projected at the filter's state and are left out";
    }
    if (bp.numerically_dropped_ > 0) {
      LOG(WARNING) << "batch (" << CalibrationModeName(mode) << "): " << bp.numerically_dropped_
                   << " scan-pose or plane observations left out, their noise not factorisable; the first: "
                   << bp.first_drop_;
    }
    if (VLOG_IS_ON(1)) {
      ResidualRms r0;
      bp.Whitened(&r0);
      VLOG(1) << "batch initial whitened RMS: corners " << r0.whitened_corner << ", poses " << r0.whitened_pose
              << ", planes " << r0.whitened_plane << ", IMU " << bp.ImuWhitenedRms();
    }
    const ceres::Solver::Summary summary = bp.Solve();
    BatchIteration bi;
    bi.solve_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    bi.rematch_s = rematch_s;
    bi.ceres_iterations = static_cast<int>(summary.iterations.size());
    bi.initial_cost = summary.initial_cost;
    bi.final_cost = summary.final_cost;
    bi.scans_matched = static_cast<int>(obs.scans.size());
    bi.plane_pairs = static_cast<int>(obs.planes.size());
    // Ceres' own verdict: a solve that ended in FAILURE or USER_FAILURE is
    // not usable, and its parameters are never written as a result.
    if (!summary.IsSolutionUsable() || !std::isfinite(summary.final_cost)) {
      return Status::Error("the batch solve failed (" + CalibrationModeName(mode) + "): " +
                           ceres::TerminationTypeToString(summary.termination_type) + ", " + summary.message);
    }
    const auto dC = ErrorOfPoses(s.C(), C0), dL = ErrorOfPoses(s.L(), L0);
    bi.change_I_C_deg = dC.first;
    bi.change_I_C_m = dC.second;
    bi.change_I_L_deg = dL.first;
    bi.change_I_L_m = dL.second;
    bi.change_dt_I_C_s = s.dt_I_C - dtC0;
    bi.change_dt_I_L_s = s.dt_I_L - dtL0;
    out.iterations.push_back(bi);
    LOG(INFO) << "batch (" << CalibrationModeName(mode) << ") outer " << it + 1 << ": " << bi.ceres_iterations
              << " iterations, " << bi.solve_s << " s, cost " << bi.initial_cost << " -> " << bi.final_cost
              << "; T_I_C moved " << bi.change_I_C_deg << " deg " << bi.change_I_C_m * 1e3 << " mm, T_I_L "
              << bi.change_I_L_deg << " deg " << bi.change_I_L_m * 1e3 << " mm";
    for (size_t k = 0; k < nodes.size(); ++k) {
      nodes[k].T_W_I = s.NodePose(k);
      nodes[k].v_W = s.V(k);
      nodes[k].b_g = s.Bg(k);
      nodes[k].b_a = s.Ba(k);
    }
    if (last_pass) break;
    const bool converged = it > 0 && bi.change_I_C_deg < o.outer_tolerance_deg &&
                           bi.change_I_C_m < o.outer_tolerance_m && bi.change_I_L_deg < o.outer_tolerance_deg &&
                           bi.change_I_L_m < o.outer_tolerance_m;
    // Variance components: scale a LiDAR family up to its residuals' spread.
    bool rescaled = false;
    if (o.estimate_family_noise && UsesLidar(mode)) {
      ResidualRms w;
      bp.Whitened(&w);
      // The variance the residuals show against the model as given (scale
      // 1): their mean square, rho0^2, times, for the scan poses, the
      // correlation in time (sweeps matched to a common map share its
      // error). The scale is that, never below 1: a model already
      // conservative in spread (rho0 << 1, as on the default suites) absorbs
      // the correlation.
      const double rho0_pose = w.whitened_pose * std::sqrt(bp.pose_noise_scale_);
      const double corr = bp.CorrelationInflation(bp.pose_blocks(), 6, o.max_correlation_lag);
      const double pose_scale = std::max(1.0, rho0_pose * rho0_pose * corr);
      if (std::abs(pose_scale / bp.pose_noise_scale_ - 1.0) > o.noise_scale_tolerance) {
        bp.pose_noise_scale_ = pose_scale;
        rescaled = true;
      }
      const double rho0_plane = w.whitened_plane * std::sqrt(bp.plane_noise_scale_);
      const double plane_scale = std::max(1.0, rho0_plane * rho0_plane);
      if (mode == CalibrationMode::kJoint && std::abs(plane_scale / bp.plane_noise_scale_ - 1.0) > o.noise_scale_tolerance) {
        bp.plane_noise_scale_ = plane_scale;
        rescaled = true;
      }
      if (rescaled) {
        VLOG(1) << "batch noise scales: scan poses " << bp.pose_noise_scale_ << ", planes " << bp.plane_noise_scale_;
      }
    }
    // The last outer iteration (or convergence) solves once more, on the
    // same observations, when the scales moved.
    if (converged || it + 1 == outer) {
      if (!rescaled) break;
      last_pass = true;
    }
  }
  out.scan_pose_noise_scale = bp.pose_noise_scale_;
  out.plane_noise_scale = bp.plane_noise_scale_;
  out.T_I_C = s.C();
  out.T_I_L = s.L();
  out.dt_I_C_s = s.dt_I_C;
  out.dt_I_L_s = s.dt_I_L;
  out.g_W = s.G();
  out.nodes = nodes;
  out.rms = bp.Rms(s, nodes, obs);
  bp.Whitened(&out.rms);
  out.residual_blocks = bp.residual_blocks();
  out.parameters = bp.parameters();
  const auto c0 = std::chrono::steady_clock::now();
  const auto marginals = bp.ComputeMarginals(&s);
  out.covariance_ok = marginals.covariance_ok;
  out.covariance_with_offsets = marginals.covariance;
  out.weak_directions = marginals.weak_directions;
  const std::string& covariance_failure = marginals.failure;
  if (o.check_covariance && out.covariance_ok) {
    Mat14 ceres_cov;
    if (bp.CeresCovariance(&s, &ceres_cov)) {
      const Eigen::Matrix<double, 14, 1> sd = out.covariance_with_offsets.diagonal().cwiseSqrt();
      double worst = 0;
      for (int i = 0; i < 14; ++i) {
        for (int j = 0; j < 14; ++j) {
          if (sd(i) > 0 && sd(j) > 0) {
            worst = std::max(worst, std::abs(out.covariance_with_offsets(i, j) - ceres_cov(i, j)) / (sd(i) * sd(j)));
          }
        }
      }
      out.covariance_check = worst;
      LOG(INFO) << "batch (" << CalibrationModeName(mode) << "): covariance against ceres::Covariance: largest "
                << "difference " << worst << " sigma_i sigma_j";
    } else {
      LOG(WARNING) << "batch (" << CalibrationModeName(mode) << "): ceres::Covariance failed (--check-covariance)";
    }
  }
  out.covariance = out.covariance_with_offsets.topLeftCorner<12, 12>();
  out.covariance_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
  if (!out.covariance_ok) {
    std::string msg = "no covariance: " + covariance_failure;
    for (const auto& w : out.weak_directions) msg += "; " + w;
    LOG(WARNING) << msg;
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace lvicalib
