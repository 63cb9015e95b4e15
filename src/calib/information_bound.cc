#include "information_bound.h"

#include <cmath>

#include <Eigen/Cholesky>

#include "batch_problem.h"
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
                              const Observations& obs, double dt_I_C_placed_s, double dt_I_L_placed_s,
                              const GroundTruth& truth) {
  InformationBound out;
  // The scan poses against the first sweep, as the batch has them: with the
  // other reference the split below does not apply.
  if (UsesLidar(mode) && options.scan_pose_reference != ScanPoseReference::kFirstScan) {
    out.failure = "the bound needs the scan poses against the first sweep (batch.scan_pose_reference first_scan)";
    return out;
  }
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
  if (UsesLidar(mode)) {
    // The scan poses: their errors against the first sweep are per-sweep
    // noise plus a drift of the map they are matched to (on the short
    // suite the increments' lag-1 autocorrelation was -0.43 to -0.50,
    // -0.5 being that of white noise, while the errors' own correlation
    // summed to 5-8.5 over 50 sweeps). The noise is split into the two
    // (WhiteAndDrift), rotation and translation apart, each whitened by
    // its marginal in the matcher's covariance, and the bound keeps the
    // white part alone: leaving out a positive-definite part of the noise
    // only adds information, so the bound stays a lower bound, loose where
    // the drift dominates. A scalar correlation inflation of the whole
    // noise, tried first, put the estimate's T_I_L rotation error at 0.5x
    // of that "bound" over 30 draws; white increments at 0.5-0.8x.
    const ScanNoiseSplit split = SplitScanNoise(obs, s, nodes);
    out.scan_rotation = split.white_rotation;
    out.scan_translation = split.white_translation;
    out.scan_rotation_drift = split.drift_rotation;
    out.scan_translation_drift = split.drift_translation;
    if (!split.ok) {
      out.failure = "the scan poses at the truth: " + split.why;
      return out;
    }
    // With the batch's drift model the bound carries the drift too (the
    // walk's states free, its steps at the truth's level): the bound of
    // that model, no longer loose.
    if (options.scan_pose_drift) bp.scan_drift_ = split;
    Vec6 v;
    v << Vec3::Constant(out.scan_rotation), Vec3::Constant(out.scan_translation);
    if (!options.scan_pose_drift) bp.pose_axis_variance_ = v;  // their rows then weigh 1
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
  const Eigen::VectorXd w = bp.FamilyRowWeights(f);
  const BatchProblem::Marginals m = bp.ComputeMarginals(&s, &w);
  out.ok = m.covariance_ok;
  out.failure = m.failure;
  out.covariance = m.covariance;
  return out;
}

}  // namespace lvicalib
