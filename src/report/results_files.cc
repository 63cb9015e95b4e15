#include "lvicalib/report/results_files.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "lvicalib/calib/truth_consistency.h"
#include "lvicalib/output_files.h"
#include "lvicalib/units.h"

namespace lvicalib {
namespace {

struct Extrinsic {
  const char* name;  // "I_C"
  Pose T;
  Mat6 P;
};

// The true extrinsic named "I_L", "I_C" or "C_L".
const Pose& TruthOf(const GroundTruth& truth, const std::string& name) {
  return name == "I_L" ? truth.T_I_L : name == "I_C" ? truth.T_I_C : truth.T_C_L;
}

std::vector<Extrinsic> ExtrinsicsOf(const ReportedSolution& s) {
  std::vector<Extrinsic> out;
  if (s.has_I_L) out.push_back({"I_L", s.T_I_L, s.covariance.block<6, 6>(6, 6)});
  if (s.has_I_C) out.push_back({"I_C", s.T_I_C, s.covariance.block<6, 6>(0, 0)});
  if (s.has_I_L && s.has_I_C) {
    const ChainedExtrinsic c = ChainCameraLidar(s.T_I_C, s.T_I_L, s.covariance);
    out.push_back({"C_L", c.T_C_L, c.covariance});
  }
  return out;
}

void Vector(std::ostream& y, const std::string& indent, const std::string& key, const Vec6& v) {
  y << indent << key << ": [" << v(0) << ", " << v(1) << ", " << v(2) << ", " << v(3) << ", " << v(4) << ", " << v(5)
    << "]\n";
}
void Vector3(std::ostream& y, const std::string& indent, const std::string& key, const Vec3& v) {
  y << indent << key << ": [" << v(0) << ", " << v(1) << ", " << v(2) << "]\n";
}

void WriteSolution(std::ostream& y, const std::string& indent, const ReportedSolution& s,
                   const std::optional<GroundTruth>& truth) {
  for (const Extrinsic& e : ExtrinsicsOf(s)) {
    const Eigen::Matrix4d M = e.T.Matrix();
    y << indent << "T_" << e.name << ":\n";
    for (int r = 0; r < 4; ++r) {
      y << indent << "  - [" << M(r, 0) << ", " << M(r, 1) << ", " << M(r, 2) << ", " << M(r, 3) << "]\n";
    }
  }
  for (const Extrinsic& e : ExtrinsicsOf(s)) {
    Vector(y, indent, std::string("rpy_xyz_") + e.name, RpyXyzDegM(e.T));
    Vector(y, indent, std::string("sigma_") + e.name, SigmaDegM(e.P));
  }
  y << indent << "# clock offsets, s: a sample stamped t_S was taken at IMU time t_S + dt_I_S\n";
  if (s.has_I_C) {
    y << indent << "dt_I_C_s: " << s.dt_I_C_s << "\n" << indent << "sigma_dt_I_C_s: " << s.SigmaDtI_C() << "\n";
  }
  if (s.has_I_L) {
    y << indent << "dt_I_L_s: " << s.dt_I_L_s << "\n" << indent << "sigma_dt_I_L_s: " << s.SigmaDtI_L() << "\n";
  }
  if (s.has_I_C && s.has_I_L) {
    y << indent << "# [dT_I_C; dT_I_L] tangent covariance (rad, m), 12x12 row by row\n";
    y << indent << "covariance_I_C_I_L:\n";
    for (int r = 0; r < 12; ++r) {
      y << indent << "  - [";
      for (int c = 0; c < 12; ++c) y << s.covariance(r, c) << (c < 11 ? ", " : "]\n");
    }
  }
  {
    y << indent << "# [dT_I_C; dT_I_L; d dt_I_C; d dt_I_L] (rad, m, s), 14x14 row by row; rows of a sensor\n"
      << indent << "# the mode does not use, and of an offset held fixed, are zero\n";
    y << indent << "covariance_with_offsets:\n";
    for (int r = 0; r < 14; ++r) {
      y << indent << "  - [";
      for (int c = 0; c < 14; ++c) y << s.covariance_with_offsets(r, c) << (c < 13 ? ", " : "]\n");
    }
  }
  if (s.filter) {
    Vector3(y, indent, "gravity_W", s.filter->g_W);
    Vector3(y, indent, "gyro_bias", s.filter->b_g);
    Vector3(y, indent, "accel_bias", s.filter->b_a);
    y << indent << "updates: {corners: " << s.filter->corner_updates << ", scans: " << s.filter->scan_updates
      << ", planes: " << s.filter->plane_updates << ", gated: " << s.filter->rejected
      << ", not factorisable: " << s.filter->singular_updates << "}\n";
    y << indent << "gated: {corners: " << s.filter->corner_gated << ", scans: " << s.filter->scan_gated
      << ", planes: " << s.filter->plane_gated << "}\n";
    y << indent << "scan_noise_scale: " << s.filter->scan_noise_scale
      << "  # the matcher's scan-pose covariance times this, from the innovations\n";
  }
  if (s.batch) {
    const BatchSolution& b = *s.batch;
    auto matrix6 = [&](const char* key, const Mat6& M) {
      y << indent << key << ":\n";
      for (int r = 0; r < 6; ++r) {
        y << indent << "  - [";
        for (int c = 0; c < 6; ++c) y << M(r, c) << (c < 5 ? ", " : "]\n");
      }
    };
    y << indent << "# ceres::Covariance, tangent of the right perturbation, [rotation (rad); translation (m)]\n";
    y << indent << "covariance_ok: " << (b.covariance_ok ? "true" : "false") << "\n";
    if (b.covariance_check >= 0) {
      y << indent << "# --check-covariance: largest |this - ceres::Covariance (SuiteSparseQR)| / (sigma_i sigma_j)\n";
      y << indent << "covariance_check_vs_ceres: " << b.covariance_check << "\n";
    }
    if (s.has_I_L) matrix6("covariance_I_L", b.covariance.block<6, 6>(6, 6));
    if (s.has_I_C) matrix6("covariance_I_C", b.covariance.block<6, 6>(0, 0));
    if (s.has_I_L && s.has_I_C) matrix6("covariance_I_L_I_C", b.covariance.block<6, 6>(6, 0));
    y << indent << "weak_directions:" << (b.weak_directions.empty() ? " []\n" : "\n");
    for (const auto& w : b.weak_directions) y << indent << "  - \"" << w << "\"\n";
    y << indent << "residual_rms: {pixels: " << b.rms.pixels << ", pose_rotation_deg: " << b.rms.pose_rotation_deg
      << ", pose_translation_m: " << b.rms.pose_translation_m << ", plane_angle_deg: " << b.rms.plane_angle_deg
      << ", plane_distance_m: " << b.rms.plane_distance_m << "}\n";
    y << indent << "# per family, residual RMS in units of the noise the problem assumed (1: the model fits)\n";
    y << indent << "whitened_residual_rms: {corners: " << b.rms.whitened_corner << ", scan_poses: "
      << b.rms.whitened_pose << ", planes: " << b.rms.whitened_plane << "}\n";
    y << indent << "# per family, the bias its observations share: chi2 = n m^T S^-1 m of the whitened residuals'\n";
    y << indent << "# mean m and measured scatter S over dof rows, z its normal deviate (about N(0, 1) for independent\n";
    y << indent << "# errors); the row (1-based, of rows) whose mean is the most standard errors (row_z) from zero, and\n";
    y << indent << "# that mean in sigmas of one observation\n";
    auto bias = [&](const char* name, const ResidualBias& r) {
      y << name << ": {z: " << r.z << ", chi2: " << r.chi2 << ", dof: " << r.dof << ", row: " << r.row + 1
        << ", rows: " << r.rows << ", row_z: " << r.row_z << ", mean: " << r.mean
        << ", observations: " << r.observations << "}";
    };
    y << indent << "whitened_residual_bias: {";
    bias("corners", b.rms.bias_corner);
    y << ", ";
    bias("scan_poses", b.rms.bias_pose);
    y << ", ";
    bias("planes", b.rms.bias_plane);
    y << "}\n";
    if (const PlaneDistanceSlope& p = b.rms.plane_distance_slope; p.planes > 0) {
      y << indent << "# the planes' distance residual against the camera's board distance: its slope (a board size\n"
        << indent << "# or LiDAR range scale error gives about that relative error), standard error, z = their ratio,\n"
        << indent << "# and the variance scale for the residuals' correlation in time (1: white)\n";
      y << indent << "plane_distance_slope: {mm_per_m: " << p.slope * 1e3
        << ", standard_error_mm_per_m: " << p.standard_error * 1e3 << ", z: " << p.z << ", planes: " << p.planes
        << ", distance_m: [" << p.d_min_m << ", " << p.d_max_m << "], correlation_scale: " << p.inflation
        << "}\n";
    }
    y << indent << "# the noise (variance) scales the batch estimated from those residuals (1: as modelled)\n";
    y << indent << "noise_scales: {scan_poses: " << b.scan_pose_noise_scale << ", planes: " << b.plane_noise_scale
      << "}\n";
    if (b.scan_drift.used) {
      y << indent << "# the scan poses' drift model (batch.scan_pose_drift), variances in units of the matcher's\n"
        << indent << "# covariance: each sweep's own noise, and the map drift's growth per sweep period\n";
      y << indent << "scan_drift: {white_rotation: " << b.scan_drift.white_rotation
        << ", white_translation: " << b.scan_drift.white_translation << ", drift_rotation: " << b.scan_drift.drift_rotation
        << ", drift_translation: " << b.scan_drift.drift_translation << "}\n";
    }
    Vector3(y, indent, "gravity_W", b.g_W);
    if (!b.nodes.empty()) {
      Vector3(y, indent, "gyro_bias", b.nodes.back().b_g);
      Vector3(y, indent, "accel_bias", b.nodes.back().b_a);
    }
    y << indent << "solver: {linear_solver: " << b.linear_solver << ", nodes: " << b.nodes.size()
      << ", residual_blocks: " << b.residual_blocks << ", parameters: " << b.parameters << "}\n";
    y << indent << "outer_iterations:\n";
    for (const auto& it : b.iterations) {
      y << indent << "  - {ceres_iterations: " << it.ceres_iterations << ", initial_cost: " << it.initial_cost << ", final_cost: " << it.final_cost
        << ", scans: " << it.scans_matched << ", planes: " << it.plane_pairs << ", change_I_C: ["
        << it.change_I_C_deg << ", " << it.change_I_C_m << "], change_I_L: [" << it.change_I_L_deg << ", "
        << it.change_I_L_m << "], change_dt_s: [" << it.change_dt_I_C_s << ", " << it.change_dt_I_L_s << "]}\n";
    }
  }
  if (truth) {
    y << indent << "error_vs_truth:  # [rotation deg, translation m]\n";
    for (const Extrinsic& e : ExtrinsicsOf(s)) {
      const PoseError err = ErrorOf(e.T, TruthOf(*truth, e.name));
      y << indent << "  " << e.name << ": [" << err.rotation_deg << ", " << err.translation_m << "]\n";
    }
    if (s.has_I_C) y << indent << "  dt_I_C_s: " << s.dt_I_C_s - truth->dt_I_C_s << "\n";
    if (s.has_I_L) y << indent << "  dt_I_L_s: " << s.dt_I_L_s - truth->dt_I_L_s << "\n";
    const TruthConsistency c = ConsistencyOf(s, *truth);
    auto number = [](double v) { return std::isfinite(v) ? std::to_string(v) : std::string(".inf"); };
    y << indent << "  # e^T P^-1 e of the error against the truth over the DoF estimated, and over the\n"
      << indent << "  # extrinsics' alone (a consistent covariance: the DoF on average over noise draws)\n"
      << indent << "  nees: {value: " << number(c.nees) << ", dof: " << c.dof
      << ", extrinsics: " << number(c.nees_extrinsics) << ", extrinsics_dof: " << c.dof_extrinsics << "}\n"
      << indent << "  # (truth - estimate) / sigma per DoF, in the order of covariance_with_offsets; 0: not estimated\n"
      << indent << "  normalized_error: [";
    for (int i = 0; i < kSolutionDof; ++i) y << c.normalized_error[i] << (i + 1 < kSolutionDof ? ", " : "]\n");
  }
  if (s.batch && s.batch->bound) {
    const InformationBound& b = *s.batch->bound;
    y << indent << "# the Cramer-Rao bound at the truth (gt_trajectory.csv): the batch problem on the true\n"
      << indent << "# states, no robust loss, each family's noise as its residuals there show it (variance\n"
      << indent << "# scales on the models below); 1-sigma in the order of covariance_with_offsets, 0: not estimated\n"
      << indent << "crlb:\n"
      << indent << "  ok: " << (b.ok ? "true" : "false") << "\n";
    if (!b.ok) y << indent << "  failure: \"" << b.failure << "\"\n";
    y << indent << "  sigma: [";
    for (int i = 0; i < kSolutionDof; ++i) {
      y << std::sqrt(std::max(0.0, b.covariance(i, i))) << (i + 1 < kSolutionDof ? ", " : "]\n");
    }
    y << indent << "  noise_at_truth: {corners: " << b.corners << ", corner_frame_correlation: "
      << b.corner_frame_correlation << ", scan_rotation: " << b.scan_rotation << ", scan_rotation_drift: "
      << b.scan_rotation_drift << ", scan_translation: " << b.scan_translation << ", scan_translation_drift: "
      << b.scan_translation_drift << ", planes: " << b.planes
      << ", imu: " << b.imu << ", bias_walk: " << b.bias_walk << "}\n";
  }
}

std::string Row(const std::string& name, const Vec6& v, bool units_mm = true) {
  char buf[200];
  std::snprintf(buf, sizeof(buf), "  %-24s %9.4f %9.4f %9.4f %9.2f %9.2f %9.2f", name.c_str(), v(0), v(1), v(2),
                (units_mm ? 1e3 : 1.0) * v(3), (units_mm ? 1e3 : 1.0) * v(4), (units_mm ? 1e3 : 1.0) * v(5));
  return buf;
}

}  // namespace

Status WriteResultsYaml(const std::string& path, const CalibrationReport& report) {
  std::ostringstream y;
  y.precision(12);
  y << "# lvicalib calibrate, mode " << report.mode << ". T_A_B: pose of B in A, p_A = T_A_B p_B.\n"
    << "# rpy_xyz: [roll, pitch, yaw] degrees (R = Rz Ry Rx), then [x, y, z] metres; sigma: 1-sigma in the\n"
    << "# same units, of the right perturbation (rotation) and the translation.\n"
    << "# status: ok, or suspect when a quality check failed (quality_warnings say which, with the figures)\n"
    << "status: " << (report.quality_warnings.empty() ? "ok" : "suspect") << "\n"
    << "quality_warnings:" << (report.quality_warnings.empty() ? " []\n" : "\n");
  for (const auto& w : report.quality_warnings) y << "  - \"" << w << "\"\n";
  const Vec3& bg = report.still_gyro_mean_radps;
  y << "# the IMU's still start, from its first sample used: length and mean gyro rate (the initial gyro bias)\n"
    << "still_start: {duration_s: " << report.still_duration_s << ", gyro_mean_radps: [" << bg.x() << ", " << bg.y()
    << ", " << bg.z() << "]}\n";
  y << "filtered:\n  mode: " << report.mode << "\n";
  WriteSolution(y, "  ", report.filtered, report.truth);
  if (report.smoothed) {
    y << "smoothed:\n  mode: " << report.mode << "\n";
    WriteSolution(y, "  ", FromBatch("", *report.smoothed), report.truth);
  }
  auto chained = [&](const char* key, const ReportedSolution& both) {
    const ChainedExtrinsic c = ChainCameraLidar(both.T_I_C, both.T_I_L, both.covariance);
    y << "  " << key << ":\n    T_C_L:\n";
    const Eigen::Matrix4d M = c.T_C_L.Matrix();
    for (int r = 0; r < 4; ++r) {
      y << "      - [" << M(r, 0) << ", " << M(r, 1) << ", " << M(r, 2) << ", " << M(r, 3) << "]\n";
    }
    Vector(y, "    ", "rpy_xyz_C_L", RpyXyzDegM(c.T_C_L));
    Vector(y, "    ", "sigma_C_L", SigmaDegM(c.covariance));
    if (report.truth) {
      const PoseError e = ErrorOf(c.T_C_L, report.truth->T_C_L);
      y << "    error_vs_truth:\n      C_L: [" << e.rotation_deg << ", " << e.translation_m << "]\n";
    }
  };
  if (report.camera_imu || report.lidar_imu) {
    y << "individual:\n";
    if (report.camera_imu) {
      y << "  camera_imu:\n";
      WriteSolution(y, "    ", FromFilter("", *report.camera_imu), report.truth);
    }
    if (report.lidar_imu) {
      y << "  lidar_imu:\n";
      WriteSolution(y, "    ", FromFilter("", *report.lidar_imu), report.truth);
    }
    if (report.camera_imu && report.lidar_imu) {
      // The daisy chain of the two individual results, T_I_C^-1 T_I_L.
      chained("chained", CombineIndividual(*report.camera_imu, *report.lidar_imu));
    }
    if (report.smoothed_camera_imu) {
      y << "  camera_imu_smoothed:\n";
      WriteSolution(y, "    ", FromBatch("", *report.smoothed_camera_imu), report.truth);
    }
    if (report.smoothed_lidar_imu) {
      y << "  lidar_imu_smoothed:\n";
      WriteSolution(y, "    ", FromBatch("", *report.smoothed_lidar_imu), report.truth);
    }
    if (report.smoothed_camera_imu && report.smoothed_lidar_imu) {
      chained("chained_smoothed", CombineIndividual(*report.smoothed_camera_imu, *report.smoothed_lidar_imu));
    }
  }
  if (!report.estimation_settings_yaml.empty()) {
    y << "# Every estimation tunable as this run used it (defaults, then the rig YAML's estimation: block,\n"
      << "# then the flags): in a rig YAML's estimation: block it reproduces the run.\n"
      << "estimation:\n"
      << report.estimation_settings_yaml;
  }
  return WriteFileAtomically(path, y.str());
}

Status WriteTimingsYaml(const std::string& path, const CalibrationReport& report, double wall_s,
                        const std::vector<std::pair<std::string, double>>& stages) {
  std::ostringstream y;
  y.precision(6);
  y << "# lvicalib calibrate: where the time went (s, wall clock). Kept apart from results.yaml, which is\n"
    << "# byte-identical across runs of the same inputs.\n"
    << "wall_s: " << wall_s << "\n";
  if (!stages.empty()) {
    y << "stages_s:\n";
    for (const auto& [name, s] : stages) y << "  " << name << ": " << s << "\n";
  }
  auto batch = [&](const char* key, const std::optional<BatchSolution>& b) {
    if (!b) return;
    y << key << ": {wall_s: " << b->wall_s << ", covariance_s: " << b->covariance_s << ", rematch_s: [";
    for (size_t i = 0; i < b->iterations.size(); ++i) y << (i ? ", " : "") << b->iterations[i].rematch_s;
    y << "], solve_s: [";
    for (size_t i = 0; i < b->iterations.size(); ++i) y << (i ? ", " : "") << b->iterations[i].solve_s;
    y << "]}\n";
  };
  batch("smoothed", report.smoothed);
  batch("smoothed_camera_imu", report.smoothed_camera_imu);
  batch("smoothed_lidar_imu", report.smoothed_lidar_imu);
  return WriteFileAtomically(path, y.str());
}

Status WriteFilterHistoryCsv(const std::string& path, const FilterSolution& s) {
  auto out = OutputFile::Create(path);
  if (!out.ok()) return out.status();
  FILE* f = (*out)->stream();
  std::fprintf(f, "# EKF history, mode %s: each extrinsic DoF and its 3-sigma bound (deg, m), then the clock\n"
               "# offsets and their 3-sigma (s, t_I = t_S + dt_I_S)\nt_s",
               CalibrationModeName(s.mode).c_str());
  static const char* kDof[6] = {"roll_deg", "pitch_deg", "yaw_deg", "x_m", "y_m", "z_m"};
  for (const char* e : {"I_C", "I_L"}) {
    for (const char* d : kDof) std::fprintf(f, ",%s_%s,%s_%s_3sigma", e, d, e, d);
  }
  std::fprintf(f, ",dt_I_C_s,dt_I_C_s_3sigma,dt_I_L_s,dt_I_L_s_3sigma\n");
  for (const auto& r : s.history) {
    std::fprintf(f, "%.4f", r.t_s);
    for (int i = 0; i < 6; ++i) std::fprintf(f, ",%.9g,%.6g", r.I_C(i), r.three_sigma_I_C(i));
    for (int i = 0; i < 6; ++i) std::fprintf(f, ",%.9g,%.6g", r.I_L(i), r.three_sigma_I_L(i));
    std::fprintf(f, ",%.9g,%.6g,%.9g,%.6g\n", r.dt_I_C_s, r.three_sigma_dt_I_C_s, r.dt_I_L_s, r.three_sigma_dt_I_L_s);
  }
  return (*out)->Commit();
}

std::string FormatCalibrationTable(const CalibrationReport& report) {
  // Rows in order: each individual mode filtered then smoothed, their chain,
  // the requested mode filtered then smoothed.
  std::vector<ReportedSolution> rows;
  if (report.camera_imu) rows.push_back(FromFilter("camera-IMU filtered", *report.camera_imu));
  if (report.smoothed_camera_imu) rows.push_back(FromBatch("camera-IMU smoothed", *report.smoothed_camera_imu));
  if (report.lidar_imu) rows.push_back(FromFilter("LiDAR-IMU filtered", *report.lidar_imu));
  if (report.smoothed_lidar_imu) rows.push_back(FromBatch("LiDAR-IMU smoothed", *report.smoothed_lidar_imu));
  if (report.camera_imu && report.lidar_imu) {
    rows.push_back(CombineIndividual(*report.camera_imu, *report.lidar_imu));
    rows.back().label = "chained filtered";
  }
  if (report.smoothed_camera_imu && report.smoothed_lidar_imu) {
    rows.push_back(CombineIndividual(*report.smoothed_camera_imu, *report.smoothed_lidar_imu));
    rows.back().label = "chained smoothed";
  }
  rows.push_back(report.filtered);
  if (report.smoothed) {
    rows.push_back(FromBatch(report.mode == "joint" ? "joint smoothed" : report.mode + " smoothed",
                             *report.smoothed));
  }
  std::ostringstream out;
  char head[200];
  for (const char* name : {"I_L", "I_C", "C_L"}) {
    std::snprintf(head, sizeof(head), "\nT_%s %-22s %9s %9s %9s %9s %9s %9s\n", name, "", "roll deg", "pitch deg",
                  "yaw deg", "x mm", "y mm", "z mm");
    std::string block;
    auto add = [&](const ReportedSolution& s) {
      // The chain of the individual results only matters for T_C_L.
      if (s.label.rfind("chained", 0) == 0 && std::string(name) != "C_L") return;
      for (const Extrinsic& e : ExtrinsicsOf(s)) {
        if (std::string(e.name) != name) continue;
        block += Row(s.label, RpyXyzDegM(e.T)) + "\n" + Row("  1-sigma", SigmaDegM(e.P)) + "\n";
        if (report.truth) {
          const PoseError err = ErrorOf(e.T, TruthOf(*report.truth, name));
          char buf[160];
          std::snprintf(buf, sizeof(buf), "    error vs truth: %.4f deg, %.2f mm\n", err.rotation_deg,
                        1e3 * err.translation_m);
          block += buf;
        }
      }
    };
    for (const auto& s : rows) add(s);
    if (block.empty()) continue;
    out << head << block;
    if (report.truth) {
      out << Row("truth", RpyXyzDegM(TruthOf(*report.truth, name))) << "\n";
    }
  }
  // Clock offsets, ms (t_I = t_S + dt_I_S).
  std::snprintf(head, sizeof(head), "\nclock offsets %-15s %11s %11s %11s %11s\n", "", "dt_I_C ms", "1-sigma",
                "dt_I_L ms", "1-sigma");
  out << head;
  auto cell = [](bool has, double v) {
    char b[32];
    if (has) {
      std::snprintf(b, sizeof(b), " %11.4f", 1e3 * v);
    } else {
      std::snprintf(b, sizeof(b), " %11s", "-");
    }
    return std::string(b);
  };
  for (const auto& s : rows) {
    if (s.label.rfind("chained", 0) == 0) continue;
    char b[64];
    std::snprintf(b, sizeof(b), "  %-26s", s.label.c_str());
    out << b << cell(s.has_I_C, s.dt_I_C_s) << cell(s.has_I_C, s.SigmaDtI_C()) << cell(s.has_I_L, s.dt_I_L_s)
        << cell(s.has_I_L, s.SigmaDtI_L()) << "\n";
  }
  if (report.truth) {
    char b[64];
    std::snprintf(b, sizeof(b), "  %-26s", "truth");
    out << b << cell(true, report.truth->dt_I_C_s) << cell(false, 0) << cell(true, report.truth->dt_I_L_s)
        << cell(false, 0) << "\n";
  }
  return out.str();
}

}  // namespace lvicalib
