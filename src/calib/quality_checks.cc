#include "lvicalib/calib/quality_checks.h"

#include <cmath>
#include <cstdio>

#include "lvicalib/units.h"

namespace lvicalib {
namespace {

std::string Format(const char* fmt, double a, double b, double c = 0, double d = 0) {
  char buf[400];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c, d);
  return buf;
}

const char* kDof[6] = {"roll", "pitch", "yaw", "x", "y", "z"};

}  // namespace

std::vector<std::string> CheckFilterQuality(const FilterSolution& f, const QualityOptions& o) {
  std::vector<std::string> out;
  struct Family {
    const char* name;
    int used, gated;
  };
  for (const Family& fam : {Family{"corner", f.corner_updates, f.corner_gated},
                            Family{"scan-pose", f.scan_updates, f.scan_gated},
                            Family{"plane", f.plane_updates, f.plane_gated}}) {
    const int total = fam.used + fam.gated;
    if (total == 0) continue;
    const double share = static_cast<double>(fam.gated) / total;
    if (share > o.max_gated_share) {
      out.push_back(std::string("filter: ") + fam.name + " updates gated: " + std::to_string(fam.gated) + " of " +
                    std::to_string(total) +
                    Format(" (%.0f %%, above %.0f %%): the data disagree with the noise the filter assumed "
                           "(likely an unmodelled clock offset, a wrong intrinsic, or sensor noise above the "
                           "model)",
                           100 * share, 100 * o.max_gated_share));
    }
  }
  return out;
}

std::vector<std::string> CheckBatchQuality(const BatchSolution& b, const FilterSolution& f, const QualityOptions& o) {
  std::vector<std::string> out;
  struct Family {
    const char* name;
    double rms;
  };
  for (const Family& fam : {Family{"corner reprojection", b.rms.whitened_corner},
                            Family{"scan-pose", b.rms.whitened_pose}, Family{"plane", b.rms.whitened_plane}}) {
    if (fam.rms > o.max_whitened_rms) {
      out.push_back(std::string("batch: ") + fam.name +
                    Format(" residuals are %.2f times the noise the covariance assumes (above %.2f): the reported "
                           "sigmas are too small for these data",
                           fam.rms, o.max_whitened_rms));
    }
  }
  // A bias the observations share: their errors are not independent, so
  // the covariance that assumes them so is too small. Corners and planes
  // only: a scan pose's error against the first sweep is the odometry's
  // drift, a random walk whose mean over one recording is not zero by
  // construction; its correlation has its own treatment (BatchOptions'
  // max_correlation_lag inflation and scan_pose_drift).
  struct Biased {
    const char* name;
    const char* observations;
    const ResidualBias& bias;
  };
  for (const Biased& fam : {Biased{"corner reprojection", "corners", b.rms.bias_corner},
                            Biased{"plane", "planes", b.rms.bias_plane}}) {
    const ResidualBias& r = fam.bias;
    if (r.dof <= 0 || !(r.z > o.max_residual_bias_sigmas)) continue;
    out.push_back(std::string("batch: ") + fam.name + " residuals share a bias: over " +
                  std::to_string(r.observations) + " " + fam.observations + " their mean is " +
                  Format("%.1f sigmas from zero (chi-square %.1f of %.0f dof; above %.1f)", r.z, r.chi2, r.dof,
                         o.max_residual_bias_sigmas) +
                  ", most on row " + std::to_string(r.row + 1) + " of " + std::to_string(r.rows) +
                  Format(" (%+.2f sigmas of one observation, ", r.mean, 0) +
                  Format("%.1f standard errors): ", r.row_z, 0) +
                  "their errors are not independent (a systematic error: for example something in the board's "
                  "plane beside the board, such as its stand, in the LiDAR's plane fit), "
                  "so the estimate may have moved by several of its own sigmas, which are too small");
  }
  // A distance error proportional to the board's distance: the board's
  // scale (or the LiDAR's range scale), which the extrinsics absorb.
  if (const PlaneDistanceSlope& p = b.rms.plane_distance_slope;
      p.planes > 0 && std::abs(p.z) > o.max_plane_distance_slope_sigmas) {
    out.push_back(
        "batch: the camera-LiDAR plane distances disagree in proportion to the board's distance: over " +
        std::to_string(p.planes) + Format(" planes at %.2f-%.2f m", p.d_min_m, p.d_max_m) +
        Format(" the camera's board distance less the LiDAR's changes by %+.2f mm per metre (%.1f standard errors;",
               p.slope * 1e3, p.z) +
        Format(" above %.1f): the board's size in the target file is likely %.2f %% ", o.max_plane_distance_slope_sigmas,
               std::abs(p.slope) * 100) +
        (p.slope > 0 ? "larger" : "smaller") +
        " than the printed board's (measure a square and correct it), or the LiDAR's range has a scale error; "
        "the extrinsics absorb it and are off");
  }
  // Filtered against smoothed, in the filter's sigma.
  const Vec6 sC = f.SigmaI_C(), sL = f.SigmaI_L();
  auto compare = [&](const char* name, const Pose& smoothed, const Pose& filtered, const Vec6& sigma) {
    const Vec6 d = Minus(smoothed, filtered);
    for (int i = 0; i < 6; ++i) {
      if (!(sigma(i) > 0)) continue;
      const double k = std::abs(d(i)) / sigma(i);
      if (k > o.max_filter_smoother_sigmas) {
        const bool rot = i < 3;
        out.push_back(std::string("filtered and smoothed ") + name + " disagree in " + kDof[i] + " by " +
                      Format("%.2f filter sigmas (%.4g ", k, rot ? std::abs(d(i)) * kDegPerRad : std::abs(d(i)) * 1e3) +
                      (rot ? "deg" : "mm") + Format(", above %.1f sigmas)", o.max_filter_smoother_sigmas, 0));
      }
    }
  };
  if (UsesCamera(b.mode)) compare("T_I_C", b.T_I_C, f.T_I_C, sC);
  if (UsesLidar(b.mode)) compare("T_I_L", b.T_I_L, f.T_I_L, sL);
  auto compare_dt = [&](const char* name, double smoothed, double filtered, double sigma) {
    if (!(sigma > 0)) return;
    const double k = std::abs(smoothed - filtered) / sigma;
    if (k > o.max_filter_smoother_sigmas) {
      out.push_back(std::string("filtered and smoothed ") + name +
                    Format(" disagree by %.2f filter sigmas (%.4g ms, above %.1f sigmas)", k,
                           std::abs(smoothed - filtered) * 1e3, o.max_filter_smoother_sigmas));
    }
  };
  if (UsesCamera(b.mode)) compare_dt("dt_I_C", b.dt_I_C_s, f.dt_I_C_s, f.SigmaDtI_C());
  if (UsesLidar(b.mode)) compare_dt("dt_I_L", b.dt_I_L_s, f.dt_I_L_s, f.SigmaDtI_L());
  return out;
}

}  // namespace lvicalib
