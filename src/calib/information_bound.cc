#include "information_bound.h"

#include <cmath>

#include <Eigen/Cholesky>

#include "batch_problem.h"
#include "sweep_rematch.h"
#include "lvicalib/residuals/camera_imu_reprojection.h"
#include "lvicalib/residuals/lidar_imu_pose.h"
#include "lvicalib/units.h"

namespace lvicalib {
namespace {

// The true angular rate in I at t_ns (rad/s), from the trajectory's
// rotation over +-half_ns (clamped to its ends); zero where it has no span.
Vec3 TrueOmega(const TruthTrajectory& traj, int64_t t_ns, int64_t half_ns) {
  const int64_t a = std::max(traj.states.front().t_ns, t_ns - half_ns);
  const int64_t b = std::min(traj.states.back().t_ns, t_ns + half_ns);
  TruthTrajectory::State sa, sb;
  if (b <= a || !traj.At(a, &sa) || !traj.At(b, &sb)) return Vec3::Zero();
  return LogQuat<double>(sa.T_W_I.q.conjugate() * sb.T_W_I.q) / NsToSeconds(b - a);
}

}  // namespace

InformationBound BoundAtTruth(const CalibrationData& d, CalibrationMode mode, const BatchOptions& options,
                              const MeasurementModelOptions& measurement, const std::vector<TrajectoryNode>& nodes_in,
                              const Observations& obs_in, double dt_I_C_placed_s, double dt_I_L_placed_s,
                              const GroundTruth& truth) {
  InformationBound out;
  // The scan poses as increments, each sweep against the one before: against
  // the first sweep their errors are a drift (at the truth of the short
  // suite their whitened lag correlations summed to 5-8.5: a sweep matched
  // to the map inherits the map's error), and the increments of a drift are
  // white (there: 1, and their level 0.77-0.85 of the matcher's model). The
  // bound then states the drift as what it is instead of a scalar
  // inflation, which mis-stated the rotation (below the bound by 0.5x over
  // 30 draws) and the translation alike.
  Observations obs = obs_in;
  if (options.scan_pose_reference == ScanPoseReference::kFirstScan) ReferToPreviousSweep(&obs);
  if (!truth.trajectory) {
    out.failure = "the truth has no trajectory (gt_trajectory.csv)";
    return out;
  }
  const TruthTrajectory& traj = *truth.trajectory;
  // The batch's W is the board frame (with the camera; LiDAR-IMU alone its
  // gauge is the first node, which any fixed frame serves): the truth is
  // moved from the simulation's room frame into it.
  const Pose T_B_W = truth.T_W_B.Inverse();
  const Mat3 R_B_W = T_B_W.q.toRotationMatrix();
  std::vector<TrajectoryNode> nodes = nodes_in;
  for (TrajectoryNode& n : nodes) {
    TruthTrajectory::State x;
    if (!traj.At(n.t_ns, &x)) {
      ++out.nodes_outside_truth;
      continue;
    }
    n.T_W_I = T_B_W * x.T_W_I;
    n.v_W = R_B_W * x.v_W;
    n.b_g = x.b_g;
    n.b_a = x.b_a;
    // The clock shifts of the factors move a node along its rates.
    n.omega_I = TrueOmega(traj, n.t_ns, 1000000);
  }
  if (out.nodes_outside_truth > 0) {
    out.failure = std::to_string(out.nodes_outside_truth) + " of " + std::to_string(nodes.size()) +
                  " nodes lie outside " + traj.path;
    return out;
  }
  State s;
  s.From(nodes, truth.T_I_C, truth.T_I_L, R_B_W * truth.gravity_W, truth.dt_I_C_s, truth.dt_I_L_s);

  // The model without the batch's inflations or robust loss: the scan poses
  // bare, as the matcher states them; every family's level is then measured.
  BatchOptions o = options;
  o.loss = "none";
  o.scan_covariance_scale = 1.0;
  o.scan_rotation_floor_deg = 0.0;
  o.scan_translation_floor_m = 0.0;
  BatchProblem bp(d, mode, o, measurement);
  bp.dt_I_C_placed_ = dt_I_C_placed_s;
  bp.dt_I_L_placed_ = dt_I_L_placed_s;
  if (Status st = bp.Preintegrate(nodes, s); !st.ok()) {
    out.failure = "preintegration at the true biases: " + st.message();
    return out;
  }
  if (Status st = bp.Build(&s, nodes, obs); !st.ok()) {
    out.failure = "the problem at the truth: " + st.message();
    return out;
  }
  // A family's variance scale: the mean square of its whitened residuals,
  // which at the truth are its measurements' errors (1 where absent).
  auto level = [&](const std::vector<ceres::ResidualBlockId>& blocks, double rms) {
    return blocks.empty() ? 1.0 : rms * rms;
  };
  BatchProblem::FamilyScales f;
  f.corners = level(bp.corner_blocks(), bp.WhitenedRms(bp.corner_blocks()));
  f.planes = level(bp.plane_blocks(), bp.WhitenedRms(bp.plane_blocks()));
  if (UsesLidar(mode)) {
    // The scan poses: rotation and translation measured apart (the matcher's
    // model can be off by different factors on each, and the drift of a
    // shared map shows in the translation more), each over its marginal
    // covariance, times its correlation in time.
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
    auto mean_square = [](const std::vector<double>& v) {
      double sum = 0;
      for (double x : v) sum += x * x;
      return v.empty() ? 1.0 : sum / v.size();
    };
    out.scan_rotation = mean_square(rot);
    out.scan_translation = mean_square(tr);
    out.scan_rotation_correlation = CorrelationInflationOf(rot, 3, options.max_correlation_lag);
    out.scan_translation_correlation = CorrelationInflationOf(tr, 3, options.max_correlation_lag);
    Vec6 v;
    v << Vec3::Constant(out.scan_rotation * out.scan_rotation_correlation),
        Vec3::Constant(out.scan_translation * out.scan_translation_correlation);
    for (int i = 0; i < 6; ++i) {
      if (!(v(i) > 0) || !std::isfinite(v(i))) {
        out.failure = "the scan poses' errors at the truth are all zero or not finite";
        return out;
      }
    }
    bp.pose_axis_variance_ = v;
  }
  // Corners: how much of their variance a frame shares (a common shift of
  // its corners), as the variance of a frame's mean error over that of
  // independent corners (1: independent).
  if (UsesCamera(mode)) {
    double common = 0, all = 0;
    int frames = 0, corners = 0;
    for (size_t k = 0; k < nodes.size(); ++k) {
      if (nodes[k].frame < 0) continue;
      const CameraFrame& fr = *d.frames[nodes[k].frame];
      const Pose T_W_I = FrameShift(d, nodes[k]).At(s.NodePose(k), s.dt_I_C);
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      int n = 0;
      for (size_t i = 0; i < fr.corners_px.size(); ++i) {
        const size_t id = static_cast<size_t>(CornerId(fr, i));
        Eigen::Vector2d e;
        if (id >= d.corners_B.size() ||
            !CameraImuReprojectionResidual(*d.camera, d.corners_B[id], fr.corners_px[i], T_W_I, s.C(), &e)) {
          continue;
        }
        e /= measurement.pixel_sigma;
        sum += e;
        all += e.squaredNorm();
        ++n;
      }
      if (n < 2) continue;
      common += sum.squaredNorm() / n;
      corners += n;
      ++frames;
    }
    if (frames > 0 && all > 0) out.corner_frame_correlation = (common / frames) / (all / corners);
  }
  f.imu = bp.ImuWhitenedRms();
  f.imu *= f.imu;
  f.bias_walk = bp.BiasWalkWhitenedRms();
  f.bias_walk *= f.bias_walk;
  out.corners = f.corners;
  out.planes = f.planes;
  out.imu = f.imu;
  out.bias_walk = f.bias_walk;
  for (double v : {f.corners, f.planes, f.imu, f.bias_walk}) {
    if (!(v > 0) || !std::isfinite(v)) {
      out.failure = "a family's residuals at the truth are all zero or not finite";
      return out;
    }
  }
  // Again, with the scan poses at their measured levels (their rows then
  // weigh 1).
  if (UsesLidar(mode)) {
    if (Status st = bp.Build(&s, nodes, obs); !st.ok()) {
      out.failure = "the problem at the truth: " + st.message();
      return out;
    }
  }
  const Eigen::VectorXd w = bp.FamilyRowWeights(f);
  const BatchProblem::Marginals m = bp.ComputeMarginals(&s, &w);
  out.ok = m.covariance_ok;
  out.failure = m.failure;
  out.covariance = m.covariance;
  return out;
}

}  // namespace lvicalib
