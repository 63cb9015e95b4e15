// The board plane in a LiDAR scan (DESIGN.md section 7): the points near the
// board's predicted pose (from the current extrinsic and the camera's board
// pose at the nearest image), a RANSAC plane among them, a least-squares
// refit on its inliers, checks against the board's size and the
// prediction, and a last fit on the inliers within the board's outline
// (not its stand). Output [n_L, d_L] with n_L^T x + d_L = 0, n_L towards the
// LiDAR (d_L > 0 is the LiDAR's distance to the plane).
#pragma once

#include <cstdint>
#include <vector>

#include "lvicalib/frontend/scan_preprocess.h"
#include "lvicalib/lie.h"
#include "lvicalib/residuals/camera_lidar_plane.h"
#include "lvicalib/status.h"

namespace lvicalib {

struct BoardPrediction {
  /// Predicted pose in L of the board's centre frame: B's axes, origin at the
  /// middle of the board's outline (so z = 0 is the board plane).
  Pose T_L_Bc;
  double width_m = 0;   ///< outer size of the board along B's x
  double height_m = 0;  ///< and along B's y
};

struct BoardPlaneOptions {
  /// Around the board, for the prediction's error. The filter searches a
  /// sweep only once the 3-sigma of the board's predicted place is within
  /// it (FilterDriver::BoardPrediction3Sigma).
  double margin_m = 0.2;
  double band_m = 0.3;              ///< +- distance from the predicted plane
  /// RANSAC inlier distance: ransac_sigmas times the LiDAR's point noise
  /// sigma_n when it is known (3: 99.7 % of a plane's points), else
  /// ransac_threshold_m.
  double point_noise_m = 0.0;
  double ransac_sigmas = 3.0;
  double ransac_threshold_m = 0.03;
  double Threshold() const { return point_noise_m > 0 ? ransac_sigmas * point_noise_m : ransac_threshold_m; }
  int ransac_iterations = 300;
  /// After RANSAC, the inliers are chosen again around the refitted plane
  /// within refit_sigmas times each point's expected spread sigma_r |n.b|
  /// (sigma_r measured on the fit, b the beam), and the plane refitted,
  /// refit_iterations times: a RANSAC band of 3 sigma_n cuts the board's
  /// points at 1.7 sigma when the board is seen more squarely than the
  /// cells sigma_n was measured on, which pulls the fit towards the random
  /// 3-point plane and shrinks the measured noise. 4: a Gaussian point is
  /// left out once in 16000.
  double refit_sigmas = 4.0;
  int refit_iterations = 3;
  /// After the refits and the checks below (which see every inlier: a wall
  /// cut to the board's outline would pass them), the inliers outside the
  /// board's outline leave and the plane is fitted once more
  /// (WithinOutline). A board's stand (or a
  /// hand or a wall at its edge) lies in the board's plane within the range
  /// noise and passes every distance test. Measured on random rig 2 (a
  /// 0.54 x 0.36 m board on a 25 mm stand, 64-ring Velodyne at 1.6 cm): the
  /// joint smoothed NEES was 114 of 14 with the stand in the fit and 14.5
  /// with a 1 mm stand.
  bool trim_to_outline = true;
  int min_inliers = 30;
  double max_angle_deg = 20.0;      ///< fitted vs predicted normal
  double max_size_excess_m = 0.15;  ///< inlier extent beyond the board's size
  double min_coverage = 0.3;        ///< inlier extent / board size, along its longer side
};

struct LidarBoardPlane {
  int64_t stamp_ns = 0;
  Vec3 n_L = Vec3::Zero();
  double d_L = 0.0;
  std::vector<Vec3> inliers;
  double rms_m = 0.0;  ///< inlier distance to the plane
  Vec3 centroid_L = Vec3::Zero();  ///< of the inliers
  /// Of [n_L, d_L], from the fit statistics (FitPlaneWithRangeNoise).
  PlaneCovariance covariance = PlaneCovariance::Zero();
};

/// The board's outline in B: x in [x_min, x_max], y in [y_min, y_max].
struct BoardExtent {
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  double width() const { return x_max - x_min; }
  double height() const { return y_max - y_min; }
};

/// The board in scan k from the camera's board pose at image j:
///   T_Lk_B = T_Lk_Cj * T_Cj_B, with
///   T_Lk_Cj = T_I_L^-1 T_W_I(t_k)^-1 T_W_I(t_j) T_I_C (the caller composes
///   it; without a trajectory, T_I_L^-1 T_I_C for the nearest image).
inline BoardPrediction PredictBoard(const Pose& T_Lk_Cj, const Pose& T_Cj_B, const BoardExtent& e) {
  const Pose T_Lk_B = T_Lk_Cj * T_Cj_B;
  const Vec3 centre_B(0.5 * (e.x_min + e.x_max), 0.5 * (e.y_min + e.y_max), 0.0);
  return BoardPrediction{T_Lk_B * Pose(Quat::Identity(), centre_B), e.width(), e.height()};
}

/// Fails with the reason (too few points in the region, no plane, wrong
/// size, tilted against the prediction): a scan without a usable board is
/// skipped by the caller, not fatal.
StatusOr<LidarBoardPlane> ExtractBoardPlane(const std::vector<Vec3>& points_L,
                                            const BoardPrediction& prediction,
                                            const BoardPlaneOptions& options);

struct RangeNoisePlaneFit;

/// The inliers on the board itself: the board's outline (width x height,
/// along the prediction's in-plane axes) placed on the points, along each
/// axis where a window of the board's size holds the most of them (the
/// middle of the optimal placements: the prediction may be centimetres
/// off, the points not), grown for each point by `sigmas` times its
/// in-plane spread sigma_r sin(theta) (theta between its beam and the
/// plane's normal, sigma_r the fit's). What lies beyond, a stand below the
/// board or a hand at its edge, leaves.
std::vector<Vec3> WithinOutline(const std::vector<Vec3>& inliers, const BoardPrediction& prediction,
                                const RangeNoisePlaneFit& fit, double sigmas);

/// Least-squares plane through points, normal towards the origin.
void FitPlane(const std::vector<Vec3>& points, Vec3* n, double* d, double* rms);

/// A plane fitted to LiDAR points whose noise is along each beam (range
/// noise): point i = true point + g_i b_i, b_i = p_i / |p_i| (the sensor at
/// the origin), g_i ~ N(0, sigma_r^2).
///
/// Bias: the plain total-least-squares fit (FitPlane) is biased for such
/// noise on a board seen off its normal. The scatter about the centroid
/// gains E[sum g_i^2 b_i b_i^T], whose normal-tangent entries
/// sigma_r^2 sum (n.b_i)(u.b_i) tilt the fitted normal by about
/// sigma_r^2 sin(2 theta) / (2 var_u), theta the incidence and var_u the
/// in-plane variance of the points along u, whatever their number: 0.36
/// degrees for 3 cm noise on a 0.9 m board at 40 degrees, more than the fit's
/// own 1-sigma (tests/frontend/plane_covariance_test.cc). The fit here
/// subtracts that expectation, sigma_r^2 (1 - 1/N) sum b_i b_i^T, from the
/// scatter before taking its smallest eigenvector,
/// with sigma_r^2 = sum r_i^2 / sum (n.b_i)^2 (N / (N - 3)) measured on the
/// fit's own residuals r_i, iterated.
///
/// Covariance (first order, residuals/camera_lidar_plane.h's model): with
/// q_i = p_i - c, in-plane eigenvectors u_k and eigenvalues lambda_k of the
/// corrected scatter, the tilt coordinates a_k = -sum (u_k.q_i) r_i /
/// lambda_k and the centroid's shift along n, sum r_i / N, have the
/// covariance of those sums with Var(r_i) = sigma_r^2 (n.b_i)^2; then
/// d n = sum a_k u_k, d d = -d n . c - d c_n.
struct RangeNoisePlaneFit {
  Vec3 n = Vec3::UnitZ();  ///< towards the sensor
  double d = 0;
  Vec3 centroid = Vec3::Zero();
  double range_sigma_m = 0;  ///< sigma_r measured on the residuals
  double rms_m = 0;          ///< residual RMS along the normal
  PlaneCovariance covariance = PlaneCovariance::Identity();
};
/// Needs at least 4 points (fewer: a unit covariance, never used by the
/// callers, which need min_inliers).
RangeNoisePlaneFit FitPlaneWithRangeNoise(const std::vector<Vec3>& points_L, int iterations = 3);

}  // namespace lvicalib
