// Checks that keep a run from being confidently wrong: a solution whose data
// disagree with the noise the estimators assumed is not a plain success.
// Each check compares a figure the run measured with a threshold of
// QualityOptions and, when it fails, says so with both numbers. The caller
// (calibrate) marks such a run `status: suspect` in results.yaml and exits
// with a distinct code.
#pragma once

#include <string>
#include <vector>

#include "lvicalib/calib/batch_refinement.h"
#include "lvicalib/calib/extrinsic_filter_run.h"

namespace lvicalib {

struct QualityOptions {
  /// Share of a family's EKF updates refused by the chi-square gate above
  /// which the run is suspect. At the 0.999 gate a consistent filter gates
  /// 0.1 % of the updates; 10 % means the data and the noise model disagree.
  double max_gated_share = 0.1;
  /// A family's whitened batch residual RMS (1 when the noise model fits)
  /// above which the run is suspect: the residuals are this many times larger
  /// than the noise the covariance was computed with.
  double max_whitened_rms = 3.0;
  /// |smoothed - filtered| per extrinsic DoF and clock offset, in the
  /// filter's own 1-sigma, above which the run is suspect: both use the same
  /// data, so a consistent pair differs by well under one sigma.
  double max_filter_smoother_sigmas = 3.0;
  /// The corners' or planes' shared residual bias z (ResidualBias,
  /// batch_refinement.h: the normal deviate of the chi-square of their mean
  /// over all rows) above which the run is suspect, in sigmas. With
  /// independent errors z is about N(0, 1) for each of the two families:
  /// 4.5 keeps the false alarm under 1e-5. Measured on the planes: 0.5-1.8
  /// on the default suite (20 and 60 s) and vlp16 (one row at a time, before
  /// 2026-12-22); 12.6 on random rig 2 with the board's stand in the LiDAR's
  /// plane fit, whose smoothed NEES was 114 of 14 (10 without the planes, 23
  /// with the stand left out). The scan poses' figure is reported, not
  /// checked: it is the odometry's drift.
  double max_residual_bias_sigmas = 4.5;
  /// The planes' distance residual growing with the board's distance
  /// (PlaneDistanceSlope, batch_refinement.h: a target file whose square
  /// size is not the printed board's, or a LiDAR range scale error), in
  /// standard errors of the slope, above which the run is suspect. z is
  /// about N(0, 1) when the sizes are right; 4.5 for the false alarm of
  /// max_residual_bias_sigmas.
  double max_plane_distance_slope_sigmas = 4.5;
};

/// The filter's checks: per family, the gated share.
std::vector<std::string> CheckFilterQuality(const FilterSolution& filter, const QualityOptions& options);

/// The batch's checks: the whitened residuals' size and shared bias, and
/// the agreement of the
/// smoothed solution with the filtered one it started from.
std::vector<std::string> CheckBatchQuality(const BatchSolution& batch, const FilterSolution& filter,
                                           const QualityOptions& options);

}  // namespace lvicalib
