// The batch problem (internal to lvicalib_calib): the Ceres problem over the
// filter's nodes with the IMU preintegration, corner, scan-pose, plane and
// prior factors (batch_problem.cc), its solve, its residual statistics, and
// the extrinsics' marginal covariance and weak directions
// (batch_marginals.cc).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Sparse>
#include <ceres/ceres.h>
#include <ceres/sphere_manifold.h>

#include "batch_state.h"
#include "factors/imu_preintegration.h"
#include "lvicalib/calib/batch_refinement.h"
#include "lvicalib/calib/measurement_models.h"

namespace lvicalib {

// The variance inflation of a series of whitened residuals `r` (`rows` a
// member, in time order): 1 + 2 sum_k rho_k, rho_k the lag-k
// autocorrelation averaged over the rows, summed while positive (at most
// max_lag). 1 with fewer than 10 members.
double CorrelationInflationOf(const std::vector<double>& r, int rows, int max_lag);

// The scan poses' errors against the first sweep split into each sweep's
// own (white) noise and the random walk of the map's drift (BatchOptions::
// scan_pose_drift): the residuals r_k of `obs` at `s` (LidarImuPoseResidual,
// no drift state), rotation and translation apart, each whitened by its
// marginal in the matcher's covariance C_k. The increments of such a series
// have variance 2 w + q and lag-1 autocovariance -w (w the white variance,
// q the drift's per sweep, in units of C_k), averaged over the three axes.
// ok false (and `why`) with fewer than 4 sweeps or where w comes out not
// positive (increments that are not anticorrelated: no per-sweep noise to
// split off).
struct ScanNoiseSplit {
  bool ok = false;
  std::string why;
  double white_rotation = 1, white_translation = 1;  ///< variance scales on C_k
  double drift_rotation = 0, drift_translation = 0;  ///< per sweep, on C_k
  int sweeps = 0;
};
ScanNoiseSplit SplitScanNoise(const Observations& obs, const State& s, const std::vector<TrajectoryNode>& nodes);

class BatchProblem {
 public:
  BatchProblem(const CalibrationData& d, CalibrationMode mode, const BatchOptions& o,
               const MeasurementModelOptions& m)
      : d_(d), mode_(mode), o_(o), m_(m) {}

  Status Preintegrate(const std::vector<TrajectoryNode>& nodes, const State& s);

  int Reintegrate(const State& s);

  // Builds the problem over `s` (which must outlive it).
  Status Build(State* s, const std::vector<TrajectoryNode>& nodes, const Observations& obs);

  ceres::Solver::Summary Solve();

  int Threads() const;

  // The problem's parameter blocks other than the extrinsics, in the State's
  // order: nodes (pose, then velocity and biases), the scan poses' drift,
  // gravity, clock offsets.
  // Never Problem::GetParameterBlocks, which lists them by memory address:
  // the columns' order, and so the factorisation's ordering and rounding,
  // would change from run to run with where the allocator put the blocks.
  std::vector<double*> NuisanceBlocks(State* s) const;

  // The Jacobian of `residual_blocks` (all when empty) in the columns of
  // `order` (manifold tangents), robust losses applied, as Eigen's sparse.
  bool SparseJacobian(const std::vector<double*>& order, const std::vector<ceres::ResidualBlockId>& residual_blocks,
                      Eigen::SparseMatrix<double>* J, bool apply_loss = true) const;

  // The covariance's blocks in the 14-vector's order [dT_I_C; dT_I_L;
  // d dt_I_C; d dt_I_L], with their offsets and sizes: those of the mode, a
  // constant offset left out.
  struct Slot {
    double* block;
    int offset, size;
  };
  std::vector<Slot> Slots(State* s) const;
  // The slots' covariance M (in slot order) placed into the 14x14.
  static void ScatterSlots(const std::vector<Slot>& slots, const Eigen::MatrixXd& M, Mat14* out);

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
    std::vector<ObservabilityDirection> directions;
  };
  // `row_weights` (one per row of the data's Jacobian, in the order of the
  // data blocks; see FamilyRowWeights): the Jacobian's rows are scaled by
  // them first, a family's noise taken as its model times 1 / weight^2.
  Marginals ComputeMarginals(State* s, const Eigen::VectorXd* row_weights = nullptr) const;

  // Row weights for ComputeMarginals: 1 / sqrt(variance scale) on each row of
  // a family's blocks (corners, scan poses, planes, IMU preintegration, bias
  // random walk), in the order of the data blocks.
  struct FamilyScales {
    double corners = 1, scan_poses = 1, planes = 1, imu = 1, bias_walk = 1;
  };
  Eigen::VectorXd FamilyRowWeights(const FamilyScales& scales) const;

  // ceres::Covariance with SuiteSparseQR, for BatchOptions::check_covariance.
  bool CeresCovariance(State* s, Mat14* out);

  // The directions of the extrinsics whose 1-sigma from the data's
  // information S (radians, metres) exceeds the thresholds.
  // `directions`: every eigen-direction of S in those units, weakest first.
  std::vector<std::string> WeakDirectionsOf(const Eigen::MatrixXd& S, bool cam,
                                            std::vector<ObservabilityDirection>* directions = nullptr) const;

  // The final residuals one observation at a time (ObservationResiduals),
  // at `s`; t_s from nodes.front().
  ObservationResiduals Residuals(const State& s, const std::vector<TrajectoryNode>& nodes) const;

  ResidualRms Rms(const State& s, const std::vector<TrajectoryNode>& nodes, const Observations& obs) const;

  // A family's whitened residuals, block after block, without the robust
  // loss; false when there are none or they cannot be evaluated.
  bool WhitenedResiduals(const std::vector<ceres::ResidualBlockId>& blocks, std::vector<double>* r) const;
  // Whitened residual RMS of a family's blocks, without the robust loss.
  double WhitenedRms(const std::vector<ceres::ResidualBlockId>& blocks) const;
  double ImuWhitenedRms() const { return WhitenedRms(imu_blocks_); }
  double BiasWalkWhitenedRms() const { return WhitenedRms(bias_blocks_); }
  const std::vector<ceres::ResidualBlockId>& corner_blocks() const { return corner_blocks_; }
  /// The variance inflation 1 + 2 sum_k rho_k of a family's whitened
  /// residuals in time order (`rows` per block), rho_k the lag-k
  /// autocorrelation averaged over the rows, summed while positive (at most
  /// max_lag): N correlated residuals carry the information of N / that
  /// many independent ones. 1 when they are white.
  double CorrelationInflation(const std::vector<ceres::ResidualBlockId>& blocks, int rows, int max_lag) const;
  /// The shared bias of a family's whitened residuals (ResidualBias); its
  /// blocks all have the first one's number of rows.
  ResidualBias WhitenedBias(const std::vector<ceres::ResidualBlockId>& blocks) const;
  /// The planes' r_p against d_C at `s` (PlaneDistanceSlope), in the order
  /// of the planes' scan nodes.
  PlaneDistanceSlope DistanceSlope(const State& s, const std::vector<TrajectoryNode>& nodes) const;
  void Whitened(ResidualRms* r) const;
  /// The redundancy of a family: its residual rows m_f less the share of
  /// them the estimate absorbs, tr(H^-1 H_f) (H: the information of all the
  /// data and priors, H_f the family's; no robust loss). A family whose
  /// noise model is right has E[sum of its whitened residuals squared] =
  /// m_f - tr(H^-1 H_f) (Foerstner's variance-component estimation), not m_f:
  /// a scan pose's residual is shared with the IMU nodes it ties, which
  /// absorb part of it. m_f when H cannot be factorised, -1 when the
  /// Jacobian cannot be evaluated.
  double Redundancy(State* s, const std::vector<ceres::ResidualBlockId>& family) const;
  const std::vector<ceres::ResidualBlockId>& plane_blocks() const { return plane_blocks_; }

  int residual_blocks() const { return problem_->NumResidualBlocks(); }
  int parameters() const { return problem_->NumParameters(); }

 private:
  // One block at the problem's current parameters, without its loss: the
  // norm of its whitened residual, and the weight rho'(norm^2) its robust
  // loss gave it in the solve (1 without a loss). False when the block
  // cannot be evaluated.
  bool WhitenedBlock(ceres::ResidualBlockId id, double* norm, double* weight) const;
  const CalibrationData& d_;
  CalibrationMode mode_;
  const BatchOptions& o_;
  const MeasurementModelOptions& m_;
  PoseManifold pose_manifold_;
  ceres::SphereManifold<3> sphere_;
  std::vector<std::unique_ptr<ImuPreintegration>> pre_;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<ceres::ResidualBlockId> data_blocks_;
  std::vector<ceres::ResidualBlockId> prior_blocks_;  ///< extrinsic and clock-offset priors (slots only)
  std::vector<ceres::ResidualBlockId> corner_blocks_, pose_blocks_, plane_blocks_, imu_blocks_, bias_blocks_,
      drift_blocks_;
  // What each block of a family observes: (node, corner id) for corners,
  // the scan pose's or the plane pair's index in the Observations.
  std::vector<std::pair<int, int>> corner_of_block_;
  std::vector<int> scan_of_block_, plane_of_block_;
  Observations obs_;  // those of the last Build
 public:
  int corners_left_out_ = 0;
  /// Scan-pose and plane factors left out because their covariance could not
  /// be factorised (SqrtInformation), and the first reason.
  int numerically_dropped_ = 0;
  std::string first_drop_;
  /// Variance scales on the scan poses (on top of the filter's) and the
  /// planes (BatchOptions::estimate_family_noise).
  double pose_noise_scale_ = 1.0, plane_noise_scale_ = 1.0;
  double filter_scan_noise_scale_ = 1.0;  ///< FilterSolution::scan_noise_scale
  /// Variance scales on a scan pose's rotation (first 3) and translation
  /// axes, D C D with D = diag(sqrt(this)) (the bound at the truth; ones:
  /// none).
  Vec6 pose_axis_variance_ = Vec6::Ones();
  /// The drift model's noise (BatchOptions::scan_pose_drift); used by Build
  /// when its ok is true, the scan poses then whitened by their white part
  /// alone and the drift a state per sweep.
  ScanNoiseSplit scan_drift_;
  const std::vector<ceres::ResidualBlockId>& drift_blocks() const { return drift_blocks_; }
  const std::vector<ceres::ResidualBlockId>& pose_blocks() const { return pose_blocks_; }
  double dt_I_C_placed_ = 0, dt_I_L_placed_ = 0;  // the filter's final offsets
};


}  // namespace lvicalib
