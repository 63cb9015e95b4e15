// lvicalib calibrate: the flags into CalibrationOptions, the files into
// CalibrationInputs, then Calibrate (calib/calibrate.h: the whole pipeline),
// results.yaml, the history CSV, timings.yaml and the terminal table.
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include <gflags/gflags.h>

#include "commands.h"
#include "common_flags.h"
#include "log_routing.h"
#include "lvicalib/calib/calibrate.h"
#include "lvicalib/report/calibration_exports.h"
#include "lvicalib/calib/estimation_settings.h"
#include "lvicalib/config/ground_truth.h"
#include "lvicalib/config/imu_config.h"
#include "lvicalib/config/rig_config.h"
#include "lvicalib/logging.h"
#include "lvicalib/output_files.h"
#include "lvicalib/report/report_data.h"
#include "lvicalib/report/results_files.h"
#include "lvicalib/report/report_writer.h"

DEFINE_string(mode, "joint", "Calibration mode: joint, camera-imu or lidar-imu.");
DEFINE_string(plane_noise, "independent",
              "Board-plane noise model (MeasurementModelOptions::PlaneNoiseModel): independent (default; floored "
              "sigmas, n and d independent) or coupled (full covariances from the fit statistics; for studies).");
DEFINE_bool(odometry_drift, false,
            "The filter carries the LiDAR odometry's drift as a state, a random walk stepping at each keyframe "
            "(ExtrinsicEkf::Options::model_odometry_drift; for studies), each scan pose then measured from the "
            "first sweep. Off (the default): each scan pose is measured from the first sweep until the gate refuses one, "
            "then from the odometry's last keyframe (estimation key filter.scan_reference).");
DEFINE_string(batch_scan_pose_reference, "first",
              "The same for the batch's scan-pose factors (BatchOptions::scan_pose_reference): first (default; "
              "long baselines, the drift taken up by the correlation inflation) or previous (for studies).");
DEFINE_bool(compare_individual, false, "Also run the individual camera-imu and lidar-imu modes and report them.");
DEFINE_string(ground_truth, "", "gt.yaml of a simulated recording: adds error rows.");
DEFINE_double(camera_rate, 10.0, "Camera frames per second used (0: all).");
DEFINE_double(init_window, 20.0, "Seconds of motion used for the hand-eye rotation of the LiDAR.");
DEFINE_double(pixel_sigma, 0.0, "Corner noise (px, 1-sigma); 0: from the detections (1.5 x the median PnP RMS, "
                                "at least 0.05 px).");
DEFINE_bool(no_batch, false, "Skip the Ceres batch refinement (filtered solution only).");
DEFINE_bool(check_covariance, false,
            "Diagnostic: also compute ceres::Covariance (SuiteSparseQR) and write the largest difference from the "
            "batch's covariance, in sigma_i sigma_j, to results.yaml (covariance_check_vs_ceres).");
DEFINE_string(linear_solver, "", "Batch linear solver: sparse_normal_cholesky or sparse_schur (default: the rig's "
                                 "solver.linear_solver).");
DEFINE_bool(fixed_time_offsets, false,
            "Hold the clock offsets dt_I_C and dt_I_L at their priors (the camchain's timeshift_cam_imu, else 0) "
            "instead of estimating them.");
DEFINE_double(time_offset_sigma, 0.005,
              "1-sigma (s) of the initial clock offsets in the EKF and of the camchain's timeshift_cam_imu as a "
              "prior: ten times the rate correlation's error on the simulator's suites, so the filter decides.");
DEFINE_double(max_time_offset, 0.5, "Clock offsets searched by rate correlation, s (either sign).");
DEFINE_double(max_gated_share, 0.1,
              "Quality check: a family's share of EKF updates refused by the gate above which the run is suspect "
              "(a consistent filter gates 0.1 %).");
DEFINE_double(max_whitened_rms, 3.0,
              "Quality check: a family's batch residual RMS in units of its assumed noise above which the run is "
              "suspect.");
DEFINE_double(max_filter_smoother_sigmas, 3.0,
              "Quality check: |smoothed - filtered| per DoF, in the filter's 1-sigma, above which the run is "
              "suspect.");
DEFINE_double(sweep_store_gb, 1.4,
              "Memory for the LiDAR sweeps decoded once and read from memory by every later pass, GB "
              "(io/sweep_store.h); the sweeps past that budget are read from the file at every pass; 0: off.");
DEFINE_bool(background_lidar_read, true,
            "Decode the LiDAR topic on a second reader of the recording while the IMU and the camera are "
            "processed (the results are the same either way; false reads it after the camera).");
DEFINE_bool(no_report, false,
            "Skip report.html, report.pdf and report_data/ (the report's plots; 'lvicalib report DIR' draws "
            "them later only if report_data/ was written).");
DEFINE_int32(outer_iterations, 3, "Batch outer iterations (re-deskew and re-match the sweeps, re-solve).");

namespace lvicalib::cli {
namespace {


struct Inputs {
  std::optional<CameraInputs> camera;
  std::unique_ptr<SensorSource> own_source;  // when there is no camera
  SensorSource* source = nullptr;
  RigConfig rig;
  ImuConfig imu_cfg;
  std::string lidar_topic;
};

Status Open(bool need_camera, bool need_lidar, Inputs* in) {
  auto imu_cfg = LoadImuConfig(FLAGS_imu);
  if (!imu_cfg.ok()) return imu_cfg.status();
  in->imu_cfg = *imu_cfg;
  if (!FLAGS_rig.empty()) {
    auto rig = LoadRigConfig(FLAGS_rig);
    if (!rig.ok()) return rig.status();
    in->rig = *rig;
  }
  if (need_camera) {
    if (FLAGS_cam.empty() || FLAGS_target.empty()) {
      return Status::Error("the camera modes need --cam camchain.yaml and --target target.yaml");
    }
    auto c = OpenCameraInputs();
    if (!c.ok()) return c.status();
    in->camera = std::move(c).value();
    in->source = in->camera->source.get();
  } else {
    auto s = OpenRecording(FLAGS_bag);
    if (!s.ok()) return s.status();
    in->own_source = std::move(s).value();
    in->source = in->own_source.get();
  }
  const auto topics = in->source->Topics();
  LVICALIB_RETURN_IF_ERROR(CheckTopic(topics, FLAGS_bag, in->imu_cfg.rostopic, {kImuType}));
  in->lidar_topic = !FLAGS_lidar_topic.empty() ? FLAGS_lidar_topic : in->rig.lidar_topic;
  if (need_lidar) {
    if (in->lidar_topic.empty()) {
      return Status::Error("mode " + FLAGS_mode + " needs the LiDAR: give --lidar-topic (or lidar.topic in --rig)");
    }
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics, FLAGS_bag, in->lidar_topic, {kPointCloud2Type}));
  }
  return Status::Ok();
}

// Whether a flag was given on the command line (a flag left at its default
// does not override the rig YAML's estimation: block).
bool Given(const char* flag) { return !gflags::GetCommandLineFlagInfoOrDie(flag).is_default; }

// CalibrationOptions: the documented defaults, then the rig YAML's
// estimation: block, then the flags given on the command line.
StatusOr<CalibrationOptions> OptionsFromFlags(CalibrationMode mode, const RigConfig& rig) {
  CalibrationOptions o;
  LVICALIB_RETURN_IF_ERROR(ApplyEstimationSettings(rig.estimation, &o));
  o.mode = mode;
  o.compare_individual = FLAGS_compare_individual;
  o.batch = !FLAGS_no_batch;
  o.detection_cache_dir = DetectionCacheDir();
  o.sweep_store_bytes = static_cast<int64_t>(std::max(0.0, FLAGS_sweep_store_gb) * 1e9);
  o.background_lidar_read = FLAGS_background_lidar_read;
  if (Given("camera_rate")) o.camera_rate_hz = FLAGS_camera_rate;
  if (Given("pixel_sigma")) o.pixel_sigma_px = FLAGS_pixel_sigma;
  if (Given("init_window")) o.init_window_s = FLAGS_init_window;
  if (Given("fixed_time_offsets")) o.fixed_time_offsets = FLAGS_fixed_time_offsets;
  if (Given("time_offset_sigma")) o.time_offset_sigma_s = FLAGS_time_offset_sigma;
  if (Given("max_time_offset")) o.max_time_offset_s = FLAGS_max_time_offset;
  if (Given("plane_noise")) {
    if (FLAGS_plane_noise == "coupled") {
      o.filter.measurement.plane_noise_model = MeasurementModelOptions::PlaneNoiseModel::kCoupled;
    } else if (FLAGS_plane_noise == "independent") {
      o.filter.measurement.plane_noise_model = MeasurementModelOptions::PlaneNoiseModel::kIndependent;
    } else {
      return Status::Error("--plane-noise: '" + FLAGS_plane_noise + "' is not independent or coupled");
    }
  }
  if (Given("odometry_drift")) o.filter.model_odometry_drift = FLAGS_odometry_drift;
  if (Given("batch_scan_pose_reference")) {
    if (FLAGS_batch_scan_pose_reference == "previous") {
      o.batch_options.scan_pose_reference = ScanPoseReference::kPreviousScan;
    } else if (FLAGS_batch_scan_pose_reference == "first") {
      o.batch_options.scan_pose_reference = ScanPoseReference::kFirstScan;
    } else {
      return Status::Error("--batch-scan-pose-reference: '" + FLAGS_batch_scan_pose_reference +
                           "' is not first or previous");
    }
  }
  o.batch_options.check_covariance = FLAGS_check_covariance;
  if (Given("outer_iterations")) o.batch_options.max_outer_iterations = FLAGS_outer_iterations;
  if (Given("max_gated_share")) o.quality.max_gated_share = FLAGS_max_gated_share;
  if (Given("max_whitened_rms")) o.quality.max_whitened_rms = FLAGS_max_whitened_rms;
  if (Given("max_filter_smoother_sigmas")) o.quality.max_filter_smoother_sigmas = FLAGS_max_filter_smoother_sigmas;
  return o;
}

}  // namespace

int RunCalibrate() {
  const auto wall0 = std::chrono::steady_clock::now();
  if (Status st = UseRigFilePaths(); !st.ok()) return Fail(st);
  if (FLAGS_bag.empty() || FLAGS_imu.empty() || FLAGS_out.empty()) {
    return Fail(Status::Error("lvicalib calibrate: --bag, --imu and --out are required (and --cam, --target, "
                              "--lidar-topic for the modes that use them)"));
  }
  auto mode = ParseCalibrationMode(FLAGS_mode);
  if (!mode.ok()) return Fail(mode.status());
  const bool need_camera = UsesCamera(*mode) || FLAGS_compare_individual;
  const bool need_lidar = UsesLidar(*mode) || FLAGS_compare_individual;
  // An unwritable --out is refused now, not after the calibration.
  std::vector<std::string> own_files = {"results.yaml", "filter_history.csv", "timings.yaml", kLogFileName};
  own_files.insert(own_files.end(), ExportFileNames().begin(), ExportFileNames().end());
  if (!FLAGS_no_report) own_files.insert(own_files.end(), {"report.html", "report.pdf", report::kReportDataDir});
  if (Status st = PrepareOutputFolder(FLAGS_out, OutputFolderOptions{FLAGS_force, own_files}); !st.ok()) {
    return Fail(st);
  }
  if (Status st = LogToFile(FLAGS_out + "/" + kLogFileName); !st.ok()) return Fail(st);
  Inputs in;
  if (Status st = Open(need_camera, need_lidar, &in); !st.ok()) return Fail(st);
  auto options = OptionsFromFlags(*mode, in.rig);
  if (!options.ok()) return Fail(options.status());
  CalibrationInputs inputs;
  inputs.source = in.source;
  inputs.imu = in.imu_cfg;
  inputs.rig = in.rig;
  if (in.camera) {
    inputs.camera = &in.camera->camera();
    inputs.camchain_path = FLAGS_cam;
    inputs.target = &in.camera->target;
    inputs.camera_topic = in.camera->topic;
  }
  inputs.lidar_topic = in.lidar_topic;
  if (!FLAGS_ground_truth.empty()) {
    auto gt = LoadGroundTruth(FLAGS_ground_truth);
    if (!gt.ok()) return Fail(gt.status());
    inputs.truth = *gt;
  }
  const double open_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  // The batch's solver settings from the rig YAML (flags win).
  BatchOptions& bo = options->batch_options;
  bo.linear_solver = FLAGS_linear_solver.empty() ? in.rig.solver.linear_solver : FLAGS_linear_solver;
  bo.loss = in.rig.solver.loss;
  bo.loss_scale_px = in.rig.solver.loss_scale_px;
  bo.max_iterations = in.rig.solver.max_iterations;
  bo.threads = FLAGS_threads > 0 ? FLAGS_threads : in.rig.solver.threads;
  options->matcher.threads = bo.threads;  // the point-to-plane solves, on the same cores
  if (in.rig.prior_T_I_C) {
    bo.prior_T_I_C = in.rig.prior_T_I_C->T_I_X;
    bo.prior_sigma_I_C = in.rig.prior_T_I_C->sigma;
  }
  if (in.rig.prior_T_I_L) {
    bo.prior_T_I_L = in.rig.prior_T_I_L->T_I_X;
    bo.prior_sigma_I_L = in.rig.prior_T_I_L->sigma;
  }
  options->on_note = [](const std::string& line) { std::printf("%s\n", line.c_str()); };

  auto result = Calibrate(inputs, *options);
  if (!result.ok()) return Fail(result.status());
  const CalibrationReport& report = result->report;
  const auto w0 = std::chrono::steady_clock::now();
  if (Status st = WriteResultsYaml(FLAGS_out + "/results.yaml", report); !st.ok()) return Fail(st);
  if (Status st = WriteFilterHistoryCsv(FLAGS_out + "/filter_history.csv", result->filter); !st.ok()) return Fail(st);
  auto exported = WriteExportFiles(FLAGS_out, report);
  if (!exported.ok()) return Fail(exported.status());
  std::string report_line;
  double report_s = 0, report_data_s = 0;
  if (!FLAGS_no_report) {
    // The report's data (which reads the overlays' sweeps and images again),
    // then the report drawn from the files, as `lvicalib report` would.
    // A report that cannot be written does not take the calibration with
    // it: the results stay, and the warning says why.
    const auto r0 = std::chrono::steady_clock::now();
    Status st = report::WriteReportData(FLAGS_out, inputs, *result);
    report_data_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
    StatusOr<report::ReportSummary> drawn = st.ok() ? report::WriteReportForResults(FLAGS_out)
                                                    : StatusOr<report::ReportSummary>(st);
    report_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
    if (drawn.ok()) {
      char line[200];
      std::snprintf(line, sizeof(line), ", report.html (%.1f MB), report.pdf (%d pages), %s/",
                    drawn->html_bytes / 1e6, drawn->pdf_pages, report::kReportDataDir);
      report_line = line;
    } else {
      LOG(WARNING) << "the report was not written: " << drawn.status().message();
      report_line = " (no report: " + drawn.status().message() + ")";
    }
  }
  const auto now = std::chrono::steady_clock::now();
  const double wall = std::chrono::duration<double>(now - wall0).count();
  // The stages: opening the inputs, the calibration's own, writing.
  std::vector<std::pair<std::string, double>> stages = result->stages_s;
  stages.insert(stages.begin(), {"open", open_s});
  stages.emplace_back("write", std::chrono::duration<double>(now - w0).count() - report_s);
  if (!FLAGS_no_report) {
    stages.emplace_back("report_data", report_data_s);
    stages.emplace_back("report", report_s - report_data_s);
  }
  if (Status st = WriteTimingsYaml(FLAGS_out + "/timings.yaml", report, wall, stages); !st.ok()) return Fail(st);
  std::printf("%s", FormatCalibrationTable(report).c_str());
  std::string written = "results.yaml, filter_history.csv, timings.yaml, " + std::string(kLogFileName);
  for (const auto& name : *exported) written += ", " + name;
  written += report_line;
  std::printf("\nWrote in %s (%.1f s): %s\n", FLAGS_out.c_str(), wall, written.c_str());
  if (!report.quality_warnings.empty()) {
    std::printf("\nSUSPECT: the result is written but failed %zu quality check(s); do not use it as is:\n",
                report.quality_warnings.size());
    for (const auto& w : report.quality_warnings) std::printf("  - %s\n", w.c_str());
    return kExitSuspect;
  }
  return 0;
}

}  // namespace lvicalib::cli
