#include "lvicalib/calib/batch_refinement.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "batch_problem.h"
#include "information_bound.h"
#include "lvicalib/logging.h"
#include "lvicalib/units.h"
#include "sweep_rematch.h"

namespace lvicalib {
namespace {

// Rotation angle (deg) and translation distance (m) between two poses.
std::pair<double, double> ErrorOfPoses(const Pose& a, const Pose& b) {
  return {AngleBetween(a.q, b.q) * kDegPerRad, (a.t - b.t).norm()};
}

}  // namespace

StatusOr<BatchSolution> RefineBatch(const CalibrationData& d, CalibrationMode mode, const FilterSolution& filter,
                                    const MeasurementModelOptions& measurement, const BatchOptions& o,
                                    const GroundTruth* truth) {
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
  if (o.scan_pose_drift && o.scan_pose_reference != ScanPoseReference::kFirstScan) {
    return Status::Error("batch.scan_pose_drift needs batch.scan_pose_reference first (the drift is a walk from the "
                         "first sweep)");
  }
  const bool drift_model = o.scan_pose_drift && UsesLidar(mode);
  BatchSolution out;
  out.mode = mode;
  out.linear_solver = o.linear_solver;
  std::vector<TrajectoryNode> nodes = filter.nodes;
  State s;
  s.From(nodes, filter.T_I_C, filter.T_I_L, filter.g_W, filter.dt_I_C_s, filter.dt_I_L_s);
  Observations obs{filter.first_scan_node, filter.scan_poses, filter.plane_pairs};
  const bool against_previous = o.scan_pose_reference == ScanPoseReference::kPreviousScan;
  if (against_previous) ReferToPreviousSweep(&obs);
  BatchProblem bp(d, mode, o, measurement);
  bp.filter_scan_noise_scale_ = filter.scan_noise_scale;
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
      auto re = Rematch(d, mode, s, nodes, obs.first_scan_node, measurement, o.rematch_map, bp.Threads(), o.progress);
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
    if (drift_model) {
      // The drift model's scales from the residuals at the current state
      // (the filter's in the first pass).
      bp.scan_drift_ = SplitScanNoise(obs, s, nodes);
      if (!bp.scan_drift_.ok) {
        LOG(WARNING) << "batch (" << CalibrationModeName(mode) << "): no drift model for the scan poses ("
                     << bp.scan_drift_.why << "); they keep the inflated model";
      } else {
        VLOG(1) << "batch scan drift model: white " << bp.scan_drift_.white_rotation << " rotation, "
                << bp.scan_drift_.white_translation << " translation; drift " << bp.scan_drift_.drift_rotation
                << ", " << bp.scan_drift_.drift_translation << " a sweep (" << bp.scan_drift_.sweeps << " sweeps)";
      }
    }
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
      // error). The scale is that, never below min_scan_noise_scale.
      // Over the redundancy instead of the rows (BatchOptions::noise_over_redundancy).
      auto share = [&](const std::vector<ceres::ResidualBlockId>& blocks, int rows) {
        if (!o.noise_over_redundancy || blocks.empty()) return 1.0;
        const double m = static_cast<double>(blocks.size() * rows), r = bp.Redundancy(&s, blocks);
        return r > 0 ? m / r : 1.0;
      };
      // The scan poses' scale, its correlation and redundancy: only for the
      // inflated model (the drift model's scales come from SplitScanNoise).
      double corr = 1.0, pose_share = 1.0, pose_scale = bp.pose_noise_scale_;
      if (!bp.scan_drift_.ok) {
        const double rho0_pose = w.whitened_pose * std::sqrt(bp.pose_noise_scale_);
        corr = bp.CorrelationInflation(bp.pose_blocks(), 6, o.max_correlation_lag);
        pose_share = share(bp.pose_blocks(), 6);
        pose_scale = std::max(o.min_scan_noise_scale, rho0_pose * rho0_pose * pose_share * corr);
      }
      const double plane_share = share(bp.plane_blocks(), 4);
      if (bp.scan_drift_.ok) {
        // The drift model: its scales refitted at the new state; a move
        // past the tolerance earns another solve.
        const ScanNoiseSplit now = SplitScanNoise(obs, s, nodes);
        auto moved = [&](double a, double b) { return std::abs(a / b - 1.0) > o.noise_scale_tolerance; };
        if (!now.ok || moved(now.white_rotation, bp.scan_drift_.white_rotation) ||
            moved(now.white_translation, bp.scan_drift_.white_translation) ||
            moved(now.drift_rotation, bp.scan_drift_.drift_rotation) ||
            moved(now.drift_translation, bp.scan_drift_.drift_translation)) {
          rescaled = true;
        }
      } else if (std::abs(pose_scale / bp.pose_noise_scale_ - 1.0) > o.noise_scale_tolerance) {
        bp.pose_noise_scale_ = pose_scale;
        rescaled = true;
      }
      const double rho0_plane = w.whitened_plane * std::sqrt(bp.plane_noise_scale_);
      const double plane_scale = std::max(1.0, rho0_plane * rho0_plane * plane_share);
      if (mode == CalibrationMode::kJoint && std::abs(plane_scale / bp.plane_noise_scale_ - 1.0) > o.noise_scale_tolerance) {
        bp.plane_noise_scale_ = plane_scale;
        rescaled = true;
      }
      if (rescaled) {
        VLOG(1) << "batch noise scales: scan poses " << bp.pose_noise_scale_ << ", planes " << bp.plane_noise_scale_
                << " (rows over redundancy " << pose_share << ", " << plane_share << "; correlation " << corr << ")";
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
  if (bp.scan_drift_.ok) {
    out.scan_drift = {true, bp.scan_drift_.white_rotation, bp.scan_drift_.white_translation,
                      bp.scan_drift_.drift_rotation, bp.scan_drift_.drift_translation};
  }
  out.plane_noise_scale = bp.plane_noise_scale_;
  out.T_I_C = s.C();
  out.T_I_L = s.L();
  out.dt_I_C_s = s.dt_I_C;
  out.dt_I_L_s = s.dt_I_L;
  out.g_W = s.G();
  out.nodes = nodes;
  out.rms = bp.Rms(s, nodes, obs);
  bp.Whitened(&out.rms);
  if (mode == CalibrationMode::kJoint) out.rms.plane_distance_slope = bp.DistanceSlope(s, nodes);
  out.residuals = bp.Residuals(s, nodes);
  if (auto traj = SmoothedTrajectory(s, nodes, *d.imu); traj.ok()) {
    out.trajectory = std::move(traj).value();
  } else {
    LOG(WARNING) << "batch (" << CalibrationModeName(mode) << "): no smoothed trajectory for the report: "
                 << traj.status().message();
  }
  out.residual_blocks = bp.residual_blocks();
  out.parameters = bp.parameters();
  const auto c0 = std::chrono::steady_clock::now();
  const auto marginals = bp.ComputeMarginals(&s);
  out.covariance_ok = marginals.covariance_ok;
  out.covariance_with_offsets = marginals.covariance;
  out.weak_directions = marginals.weak_directions;
  out.directions = marginals.directions;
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
  if (truth != nullptr && truth->trajectory) {
    const auto b0 = std::chrono::steady_clock::now();
    out.bound = BoundAtTruth(d, mode, o, measurement, nodes, obs, filter.dt_I_C_s, filter.dt_I_L_s, *truth);
    if (!out.bound->ok) {
      LOG(WARNING) << "batch (" << CalibrationModeName(mode) << "): no information bound at the truth: "
                   << out.bound->failure;
    }
    VLOG(1) << "batch (" << CalibrationModeName(mode) << "): bound at the truth in "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - b0).count()
            << " s; variance scales there: corners " << out.bound->corners << " (frame common "
            << out.bound->corner_frame_correlation << "), scan rotation " << out.bound->scan_rotation
            << " (drift " << out.bound->scan_rotation_drift << " a sweep), translation "
            << out.bound->scan_translation << " (" << out.bound->scan_translation_drift << "), planes "
            << out.bound->planes << ", IMU " << out.bound->imu << ", bias walk " << out.bound->bias_walk;
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace lvicalib
