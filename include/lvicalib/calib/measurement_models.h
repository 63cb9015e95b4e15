// How each measurement is formed and weighted, the same in the filter and
// in the batch: the corner noise, the scan-pose noise and the board-plane
// noise (the residuals themselves are in residuals/). Both estimators take
// these options, so neither depends on the other's option struct.
#pragma once

#include "lvicalib/calib/calibration_data.h"
#include "lvicalib/frontend/board_plane.h"
#include "lvicalib/frontend/camera_frontend.h"
#include "lvicalib/residuals/camera_lidar_plane.h"

namespace lvicalib {

struct MeasurementModelOptions {
  /// Corner noise, px (1-sigma). `calibrate` sets it from the detections
  /// (--pixel-sigma).
  double pixel_sigma = 0.5;
  /// Scan-pose noise: the matcher's covariance (the inverse of its
  /// point-to-plane Hessian over the inliers' measured residual variance)
  /// times `scan_covariance_scale`, plus these floors (1-sigma): the model
  /// itself, 1 and none by default. Each estimator puts its own inflation on
  /// it (FilterRunOptions::scan_covariance_scale, BatchOptions::
  /// scan_covariance_scale, with the measured reasons there) and scales it
  /// from the data: the filter from its innovations
  /// (FilterRunOptions::scan_noise_block), the batch from its residuals
  /// (BatchOptions::estimate_family_noise).
  double scan_covariance_scale = 1.0;
  double scan_rotation_floor_deg = 0.0;
  double scan_translation_floor_m = 0.0;
  /// Board-plane noise model (residuals/camera_lidar_plane.h):
  /// kIndependent (the default): n and d independent, each with its own
  /// marginal variance. LiDAR: the tilt covariance of the fit
  /// (FitPlaneWithRangeNoise) along its two principal directions, and d's
  /// variance at the LiDAR, which holds c^T S c, the tilt about the inliers'
  /// centroid c (tests/calib/plane_noise_model_test.cc); camera: the board
  /// pose's covariance. Each floored by the four values below. (Before
  /// 2026-12-22 the LiDAR's were rms / (half the board's size sqrt(n)), isotropic,
  /// and rms / sqrt(n) for d: 2-5x too small on boards seen off their
  /// normal or with a short side, so that the filter gated 12-29 % of the
  /// plane pairs on 7 of 40 random rigs.)
  /// kCoupled: the full covariances from the statistics (the LiDAR's
  /// FitPlaneWithRangeNoise, the camera's BoardPlaneCovarianceInCamera), with
  /// the tilt-distance correlation, plus the four values below added as a
  /// tilt about the plane's centre and a shift along its normal. Each model
  /// is right in isolation against Monte Carlo
  /// (tests/frontend/plane_covariance_test.cc), but kCoupled constrains the
  /// distance at the centroid to about a millimetre, where the plane pairs
  /// share a bias of a quarter sigma that is not yet found (the batch's
  /// shared-bias check flags 3 of 40 random rigs for it, and the smoothed
  /// NEES median rises from 10.2 to 12.5 of 14), so it is for studies
  /// (--plane-noise coupled), not the default.
  enum class PlaneNoiseModel { kIndependent, kCoupled };
  PlaneNoiseModel plane_noise_model = PlaneNoiseModel::kIndependent;
  /// 1-sigma: the floors (kIndependent) or the added noise (kCoupled) for
  /// what the statistics cannot see (deskew residue, a range bias that
  /// varies over the board, a beam or lens model error).
  double lidar_plane_angle_deg = 0.5, lidar_plane_distance_m = 0.003;
  double camera_plane_angle_deg = 0.03, camera_plane_distance_m = 0.0005;
  /// A sweep's board plane is searched only with an accepted image this
  /// near, s (the plane pair's two halves are then at most this far apart).
  double plane_image_window_s = 0.1;
  /// The LiDAR's board-plane extraction (frontend/board_plane.h); its
  /// point_noise_m is the LiDAR's point noise (CalibrationData).
  BoardPlaneOptions board_plane;
};

/// The covariance given to a scan-matching pose: the matcher's (inverse of
/// its information) scaled, plus the floors of `options`.
Mat6 ScanCovariance(const Mat6& information, const MeasurementModelOptions& options);
/// A scan pose's covariance inflated as an estimator's own model does
/// (FilterRunOptions::, BatchOptions::scan_covariance_scale): `scale` times
/// it, plus the floors (1-sigma, [rotation; translation]) as variances.
Mat6 InflatedScanCovariance(const Mat6& covariance, double scale, double rotation_floor_deg,
                            double translation_floor_m);

/// Covariance of an image's board plane [n_C, d_C] under the options'
/// plane_noise_model (the board's centre from `extent`, when given).
PlaneCovariance CameraPlaneNoise(const CameraFrame& frame, const BoardExtent* extent,
                                 const MeasurementModelOptions& options);
/// Covariance of a sweep's board plane [n_L, d_L] under the options'
/// plane_noise_model.
PlaneCovariance LidarPlaneNoise(const LidarBoardPlane& plane, const MeasurementModelOptions& options);

/// The board plane of a deskewed sweep whose IMU pose is T_W_Ik (W = the
/// board frame, so the board is predicted at T_I_L^-1 T_W_Ik^-1), searched
/// only when the board's outline is known and an accepted image lies within
/// plane_image_window_s of the sweep (scan.stamp_ns on the IMU clock; the
/// images' stamps plus dt_I_C_ns). On success fills `out`'s plane_L and
/// its covariance.
bool FindSweepBoardPlane(const CalibrationData& data, const MeasurementModelOptions& options, const LidarScan& scan,
                         const Pose& T_W_Ik, const Pose& T_I_L, int64_t dt_I_C_ns, PlanePairObservation* out);

}  // namespace lvicalib
