// The error-state EKF (DESIGN.md section 5): IMU pose, velocity, biases,
// gravity direction, T_I_C and T_I_L, the stochastic clone of T_W_I at the
// reference sweep of the scan poses (Options::scan_reference: the odometry's
// last keyframe, or the first sweep kept to the end), and the LiDAR
// odometry's drift. Updates: the board corners of each image (camera-IMU
// family), the scan-matching pose of each scan against the reference
// (LiDAR-IMU family), and the board plane of a scan against the board plane
// of the next image (camera-LiDAR family, the paper's eq. 1): the scan's pose
// waits in a second clone for its image and is dropped after it. DESIGN.md
// section 5 measures each scan against the first; the keyframe reference and
// the drift state e_odo (Options::model_odometry_drift) are not in it.
//
// Error state (49), right rotation perturbations (lie.h):
//   [dtheta_W_I, dp_W_I, dv_W, db_g, db_a] (15) | dg (2) | dT_I_C (6) |
//   dT_I_L (6) | dT_W_Ir (6, reference clone) | dT_W_Ii (6, pending scan clone) |
//   d dt_I_C (1) | d dt_I_L (1) | e_odo (6, the odometry's drift: a motion of L1's map, [rotation; translation])
// Clock offsets (t_I = t_S + dt_I_S, residuals/time_offset.h): the driver
// processes an image at IMU time t_C + dt_I_C and a sweep at t_L + dt_I_L
// with the current estimates, so a measurement of "now" gets
// d r / d dt = (d r / d T_W_I) [omega_I; v_W] at the current rate. A clone
// keeps the rate and the offset of its time; later it stands for the pose
// at its stamp plus the current offset through ShiftPoseInTime.
// Gravity: g_W = |g| u, u on the unit sphere, u <- normalize(u + B dg) with
// B an orthonormal basis of the plane orthogonal to u. It enters the IMU
// error dynamics as dv' = ... + |g| B dg.
// Update: innovation y = -r (r = h - z, residuals/camera_imu_reprojection.h),
// H = d r / d x, S = H P H^T + sigma^2 I, a chi-square gate on y^T S^-1 y,
// Joseph form P = (I - K H) P (I - K H)^T + K R K^T.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "lvicalib/camera_model.h"
#include "lvicalib/ekf/imu_propagation.h"
#include "lvicalib/residuals/camera_lidar_plane.h"
#include "lvicalib/residuals/time_offset.h"

namespace lvicalib {

class ExtrinsicEkf {
 public:
  static constexpr int kDim = 49;
  static constexpr int kG = 15, kC = 17, kL = 23, kClone = 29, kScan = 35, kDtC = 41, kDtL = 42, kOdo = 43;
  using MatX = Eigen::Matrix<double, kDim, kDim>;

  /// The sweep each scan pose is measured from (Options::scan_reference).
  enum class ScanReference {
    /// The first sweep (L1), cloned once: each update is z = T_L1_Lk as the
    /// odometry gives it (the paper's form), the map's accumulated drift
    /// included.
    kFirstScan,
    /// The odometry's last keyframe r, cloned again each time a sweep joins
    /// the map: each update is the relative pose z_r^-1 z_k between two
    /// sweeps matched against the same map, so the drift they share (the
    /// map's error before the keyframe) cancels, with the two matches'
    /// covariances (RelativeScanPoseBetween, residuals/lidar_imu_pose.h).
    /// On random rigs 5, 15 and 25 of the study (30 s, 16 to 128 rings,
    /// 1.7-4 cm) the filter's scan innovations against L1 were 71-77 mm
    /// (median) on the sparse and noisy two, with a lag-1 autocorrelation
    /// of 0.85-0.9 in translation, and gated 38-44 % of the scan updates.
    /// Over the 40 rigs of the study (30 s) it turned 10 suspect runs
    /// into calibrated ones and none the other way, with the smoothed
    /// errors' percentiles about unchanged. Its cost: the short baselines
    /// carry less of the lever arm, and on random rigs 16, 34 and 36 (their
    /// plane updates then almost all gated, the runs marked suspect as
    /// before) the filtered T_I_L translation ended 26-44 mm off with a
    /// 3-sigma of 8-15 mm (NEES 139-287; the smoother 1-3 mm); on the
    /// yaw-only recording of calibrate_command_test the filter ended 3.3
    /// sigma (1.2 degrees) from the smoother in the directions that motion
    /// leaves unobserved: each new clone is linearised at a new estimate.
    kLastKeyframe,
    /// The first sweep until the gate refuses a scan pose (the odometry's
    /// drift then shows above the noise and the state's uncertainty), the
    /// last keyframe from the next keyframe on: the paper's form where the
    /// odometry holds, kLastKeyframe where it drifts. Over the 40 rigs: 31
    /// calibrated against 22 with kFirstScan, none the other way; the
    /// yaw-only recording and the 60 s default suite, which gate no scan
    /// pose, as with kFirstScan; rig 34's filter still 38 mm off in T_I_L
    /// (NEES 259). What the drift put into the state before the first
    /// refusal stays: ekf_test's odometry, drifting from its first sweep,
    /// leaves T_I_L 5 sigma out.
    kLastKeyframeOnceGated,
  };

  struct Options {
    double pixel_sigma = 0.5;      ///< corner noise, px
    double gate_probability = 0.999;
    ScanReference scan_reference = ScanReference::kLastKeyframeOnceGated;
    /// The scan poses z = T_L1_Lk come from a scan-to-map odometry whose
    /// keyframes join the map at their own estimated poses: its error is a
    /// random walk common to every later sweep, not independent per sweep.
    /// With this on the filter carries that drift as the state
    /// e_odo, a motion of the map in L1 (on the left of z: a drift in z's own
    /// right tangent would turn with the sweep and mimic R_I_L), zero at the
    /// first sweep, whose covariance grows by the keyframe's own match
    /// covariance (moved to L1) each time a sweep joins the map
    /// (ScanMatch::keyframe). Off: DESIGN.md's and the paper's form, each z
    /// independent; on sparse or noisy LiDARs that gated a quarter to half
    /// of the scan updates (random rigs 5, 10, 13, 15, 19: 26-44 %), and in
    /// tests/ekf/extrinsic_ekf_test.cc's drifting odometry 81 % (0.8 % with
    /// the state) with T_I_L 14 sigma out. Off by default all the same: on 8
    /// random rigs (30 s) the state turned 2 suspect runs into calibrated
    /// ones and 1 calibrated into suspect, made the filtered T_I_L rotation
    /// 2-7x less accurate on the rigs whose odometry barely drifts (its step,
    /// the keyframe's inflated match covariance, is larger than their real
    /// drift), and on a yaw-only recording left the filter 3.8 sigma from the
    /// smoother in the unobservable directions. The drift's step should be
    /// estimated from the data first (a separate issue). The drift is one
    /// of the map against L1: on, the scans are measured from the first
    /// sweep whatever scan_reference says.
    bool model_odometry_drift = false;
  };

  /// P0 covers the first 29 states and the two offsets (kDtC, kDtL); the
  /// clones' blocks are filled when they are made, e_odo's by the keyframes.
  /// A zero variance holds an offset at its initial value.
  ExtrinsicEkf(const ImuState& imu, const Vec3& g_W, const Pose& T_I_C, const Pose& T_I_L, double dt_I_C_s,
               double dt_I_L_s, const MatX& P0, const ImuNoise& noise, const Options& options);

  /// Also sets the current angular rate to b's bias-corrected gyro.
  void Propagate(const ImuSample& a, const ImuSample& b);

  /// P <- Phi P Phi^T + Q for Propagate's Phi: the identity but for its
  /// first 15 rows, Phi15 on the IMU block and Phi_p_g, Phi_v_g (3x2) in the
  /// dp and dv rows at the gravity direction's columns kG; Q is Q15 on the
  /// IMU block. Computes only P's first 15 rows and columns, which are all
  /// that change (2 x 15 x 49^2 multiplications, not 2 x 49^3).
  static void PropagateCovariance(const Mat15& Phi15, const Mat15& Q15, const Eigen::Matrix<double, 3, 2>& Phi_p_g,
                                  const Eigen::Matrix<double, 3, 2>& Phi_v_g, MatX* P);
  /// One image's corners (ids into X_W). Returns false when gated out.
  bool UpdateCorners(const CameraModel& camera, const std::vector<Vec3>& X_W,
                     const std::vector<Eigen::Vector2d>& z_px);

  /// A scan at the current IMU time: the first one clones T_W_I (L1 is its
  /// LiDAR frame; z and the covariance are ignored); later ones update with
  /// z = T_L1_Lk and its covariance (6x6, [rotation; translation]), taken
  /// from the reference sweep (Options::scan_reference). `keyframe`: the
  /// sweep joined the matcher's map (it becomes the reference; the drift's
  /// step). Returns false when gated out; a gated keyframe still becomes
  /// the reference (its clone is the filter's pose, its z the odometry's).
  bool UpdateScanPose(const Pose& z_T_L1_Lk, const Mat6& covariance, bool keyframe = false);
  /// The scan pose T_L1_Lk that the state predicts for a scan now (the
  /// matcher's initial guess, drift included), once the first scan is
  /// cloned: the reference's odometry pose times the motion the state
  /// predicts from the reference, so it lies in the odometry's own frame.
  Pose PredictScanPose() const;

  /// The LiDAR's board plane in a scan at the current IMU time: clones the
  /// pose, replacing any plane still waiting for its image. `covariance`
  /// of [n_L, d_L] (residuals/camera_lidar_plane.h).
  void HoldScanPlane(const PlaneObservation& plane_L, const PlaneCovariance& covariance);
  /// The camera's board plane in the image at the current IMU time: updates
  /// with the waiting scan plane (if any), then drops the scan clone.
  bool UpdatePlanePair(const PlaneObservation& plane_C, const PlaneCovariance& covariance);

  const ImuState& imu() const { return imu_; }
  const Pose& T_I_L() const { return T_I_L_; }
  const Pose& T_I_C() const { return T_I_C_; }
  double dt_I_C() const { return dt_I_C_; }  ///< s, t_I = t_C + dt_I_C
  double dt_I_L() const { return dt_I_L_; }  ///< s, t_I = t_L + dt_I_L
  /// The IMU's angular rate and velocity at the filter's time.
  ImuRate rate() const { return ImuRate{omega_I_, imu_.nav.v_W}; }
  Vec3 g_W() const { return g_norm_ * u_; }
  const MatX& P() const { return P_; }
  /// The corner noise of the next updates, px.
  void set_pixel_sigma(double sigma_px) { options_.pixel_sigma = sigma_px; }
  /// Whether the first scan (the one that defines L1) is cloned.
  bool has_first_scan() const { return cloned_; }
  int updates() const { return updates_; }
  int rejected() const { return rejected_; }
  /// Updates refused because the innovation covariance could not be
  /// factorised (not positive definite, or not finite).
  int singular() const { return singular_; }
  int scan_updates() const { return scan_updates_; }
  int plane_updates() const { return plane_updates_; }
  /// Updates refused by the chi-square gate, per family.
  int corner_gated() const { return corner_gated_; }
  int scan_gated() const { return scan_gated_; }
  /// The normalised innovation squared y^T S^-1 y of the last update, gated or not.
  double last_chi2() const { return last_chi2_; }
  int plane_gated() const { return plane_gated_; }

 private:
  Eigen::Matrix<double, 3, 2> GravityBasis() const;

  ImuState imu_;
  Vec3 u_;
  double g_norm_;
  Pose T_I_C_, T_I_L_;
  double dt_I_C_ = 0, dt_I_L_ = 0;
  Vec3 omega_I_ = Vec3::Zero();
  bool cloned_ = false;
  Pose T_W_I1_;              // the reference sweep's IMU pose (the clone)
  ImuRate rate_I1_;          // the rate at the reference clone
  double dt_I_L_at_I1_ = 0;  // the LiDAR offset when it was cloned
  Pose z_ref_;               // the reference sweep's T_L1_Lr from the odometry (I for L1)
  Mat6 C_ref_ = Mat6::Zero();  // its match covariance (0 for L1)
  bool gated_from_first_ = false;  // kLastKeyframeOnceGated: a scan pose was refused
  void CloneReference();
  void ClonePoseCovariance(int slot);  // P's rows and columns of a clone (kClone, kScan) from the pose's
  Vec6 e_odo_ = Vec6::Zero();  // the odometry's drift (state kOdo)
  bool UpdateScanPoseAgainstClone(const Pose& z, const Mat6& covariance, const Mat6* d_z_d_e_odo);
  MatX P_;
  bool Update(const Eigen::MatrixXd& H, const Eigen::VectorXd& y, const Eigen::MatrixXd& R);
  ImuNoise noise_;
  Options options_;
  int singular_ = 0;
  int updates_ = 0, rejected_ = 0, scan_updates_ = 0, plane_updates_ = 0;
  int corner_gated_ = 0, scan_gated_ = 0, plane_gated_ = 0;
  double last_chi2_ = 0;
  bool scan_held_ = false;
  Pose T_W_Ii_;
  ImuRate rate_Ii_;
  double dt_I_L_at_Ii_ = 0;
  PlaneObservation plane_L_;
  PlaneCovariance plane_L_covariance_ = PlaneCovariance::Zero();
  void DropScanClone();
};

/// Chi-square quantile for `dof` degrees of freedom (Wilson-Hilferty).
double ChiSquareQuantile(int dof, double probability);

}  // namespace lvicalib
