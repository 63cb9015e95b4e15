// The error-state EKF (DESIGN.md section 5): IMU pose, velocity, biases,
// gravity direction, T_I_C and T_I_L, and the stochastic clone of T_W_I at
// the first LiDAR scan (kept to the end). Updates: the board corners of each
// image (camera-IMU family), the scan-matching pose of each scan against the
// first (LiDAR-IMU family), and the board plane of a scan against the board
// plane of the next image (camera-LiDAR family, the paper's eq. 1): the scan's
// pose waits in a second clone for its image and is dropped after it.
//
// Error state (43), right rotation perturbations (lie.h):
//   [dtheta_W_I, dp_W_I, dv_W, db_g, db_a] (15) | dg (2) | dT_I_C (6) |
//   dT_I_L (6) | dT_W_I1 (6, first-scan clone) | dT_W_Ii (6, pending scan clone) |
//   d dt_I_C (1) | d dt_I_L (1)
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
  static constexpr int kDim = 43;
  static constexpr int kG = 15, kC = 17, kL = 23, kClone = 29, kScan = 35, kDtC = 41, kDtL = 42;
  using MatX = Eigen::Matrix<double, kDim, kDim>;

  struct Options {
    double pixel_sigma = 0.5;      ///< corner noise, px
    double gate_probability = 0.999;
  };

  /// P0 covers the first 29 states and the two offsets (kDtC, kDtL); the
  /// clones' blocks are filled when they are made. A zero variance holds an
  /// offset at its initial value.
  ExtrinsicEkf(const ImuState& imu, const Vec3& g_W, const Pose& T_I_C, const Pose& T_I_L, double dt_I_C_s,
               double dt_I_L_s, const MatX& P0, const ImuNoise& noise, const Options& options);

  /// Also sets the current angular rate to b's bias-corrected gyro.
  void Propagate(const ImuSample& a, const ImuSample& b);
  /// One image's corners (ids into X_W). Returns false when gated out.
  bool UpdateCorners(const CameraModel& camera, const std::vector<Vec3>& X_W,
                     const std::vector<Eigen::Vector2d>& z_px);

  /// A scan at the current IMU time: the first one clones T_W_I (the
  /// reference of L1); later ones update with z = T_L1_Lk and its covariance
  /// (6x6, [rotation; translation]). Returns false when gated out.
  bool UpdateScanPose(const Pose& z_T_L1_Lk, const Mat6& covariance);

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
  /// The first scan's IMU pose T_W_I1 (the reference of L1), once cloned.
  bool has_first_scan() const { return cloned_; }
  const Pose& T_W_I1() const { return T_W_I1_; }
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
  Pose T_W_I1_;
  ImuRate rate_I1_;          // the rate at the first-scan clone
  double dt_I_L_at_I1_ = 0;  // the LiDAR offset when it was cloned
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
