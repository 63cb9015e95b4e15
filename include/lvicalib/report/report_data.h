// What the report is drawn from, kept beside results.yaml so that
// `lvicalib report RESULTS_DIR` redraws it without recomputing.
//
// `calibrate` writes <out>/report_data/ (WriteReportData):
//   report_data.yaml   the inputs (files, topics, frame ids), the run's notes,
//                      the noise assumed, the overlays' index
//   corners.csv        each corner of the final batch solve: frame, time,
//                      detected pixel, reprojection error, robust weight
//   scan_poses.csv     each scan-pose residual: rotation, translation,
//                      whitened norm, weight
//   planes.csv         each camera-LiDAR plane residual: angle, distance,
//                      whitened norm, weight
//   imu.csv            angular rate and specific force, bin means
//   observability.csv  the extrinsics' information directions (weakest first)
//   overlay_<k>.png    a camera image (grey, downscaled) and
//   overlay_<k>.csv    the sweep nearest to it projected into it: pixel,
//                      range, distance to the camera's board plane
// ReadReportData reads them back with results.yaml and filter_history.csv.
// Times are seconds since the main mode's filter start (its first node).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lvicalib/calib/calibrate.h"
#include "lvicalib/status.h"

namespace lvicalib::report {

inline constexpr char kReportDataDir[] = "report_data";

struct ReportDataOptions {
  /// Sweeps drawn over the image nearest in time, spread over the recording
  /// (the paper's overlay figure).
  int overlays = 3;
  /// Points of a sweep within this distance of the camera's board plane,
  /// and inside the board's outline, are drawn as the board's, m: a
  /// VLP-16's 3 cm range noise at 5 sigma plus a few centimetres of
  /// extrinsic error, and less than a board's distance from its stand or a
  /// wall behind it.
  double board_slab_m = 0.2;
  /// The overlays' images are downscaled to at most this width, px (the
  /// report's figure is about 700 pt wide).
  int overlay_width_px = 960;
  /// At most this many points of a sweep are kept for its overlay (every
  /// k-th): a 128-ring sweep has 260 k, more than a figure can show.
  int max_overlay_points = 40000;
  /// The IMU plot's bins, s: 50 Hz keeps the excitation of a hand-held or
  /// vehicle sequence (a few Hz) and drops the vibration.
  double imu_bin_s = 0.02;
};

/// Writes <dir>/report_data/ from a finished calibration. The overlays read
/// their sweeps and images again from `inputs.source`. Fails naming the
/// file that could not be written; a sweep or image that cannot be read
/// again leaves its overlay out with a warning.
Status WriteReportData(const std::string& dir, const CalibrationInputs& inputs, const CalibrationResult& result,
                       const ReportDataOptions& options = {});

/// One solution's row of the summary, as results.yaml has it.
struct SolutionRow {
  std::string label;  ///< e.g. "joint smoothed", "camera-IMU filtered", "chained smoothed"
  std::string extrinsic;  ///< "I_L", "I_C" or "C_L"
  double rpy_xyz[6] = {0, 0, 0, 0, 0, 0};    ///< deg, m
  double sigma[6] = {0, 0, 0, 0, 0, 0};      ///< deg, m
  bool has_error = false;
  double error_deg = 0, error_m = 0;         ///< against the ground truth
};
struct OffsetRow {
  std::string label, offset;  ///< offset: "dt_I_C" or "dt_I_L"
  double value_s = 0, sigma_s = 0;
  bool has_error = false;
  double error_s = 0;
};

struct FilterHistory {
  std::vector<std::string> columns;       ///< the CSV header
  std::vector<std::vector<double>> rows;  ///< one per row, by column
  int Column(const std::string& name) const;  ///< -1 if absent
};

struct Overlay {
  std::string png;  ///< absolute path
  double scan_t_s = 0, image_t_s = 0;
  int width = 0, height = 0;  ///< the camera image's full size, px
  std::vector<double> u, v, range_m, board_mm;  ///< board_mm NaN off the board
};

struct ReportData {
  std::string dir;
  // results.yaml
  std::string status, mode;
  std::vector<std::string> quality_warnings;
  std::vector<SolutionRow> solutions;
  std::vector<OffsetRow> offsets;
  bool has_smoothed = false;
  double smoothed_rpy_xyz_I_C[6] = {0}, smoothed_rpy_xyz_I_L[6] = {0};
  double smoothed_dt_I_C_s = 0, smoothed_dt_I_L_s = 0;
  double rms_pixels = 0, rms_pose_rotation_deg = 0, rms_pose_translation_m = 0, rms_plane_angle_deg = 0,
         rms_plane_distance_m = 0;
  std::vector<std::string> weak_directions;
  std::vector<std::string> estimation_yaml;  ///< the echoed options, line by line
  // filter_history.csv
  FilterHistory history;
  // report_data/
  bool has_report_data = false;
  std::vector<std::pair<std::string, std::string>> inputs;  ///< (what, value)
  std::vector<std::string> notes;
  double pixel_sigma_px = 0, lidar_point_noise_m = 0;
  double still_start_s = 0, still_end_s = 0;  ///< the IMU's still start (empty if equal)
  double weak_rotation_deg = 0, weak_translation_m = 0;
  int image_width = 0, image_height = 0;
  struct Corner {
    int frame;
    double t_s, u, v, e_u, e_v, weight;
  };
  std::vector<Corner> corners;
  struct Residual {
    double t_s, a, b, whitened, weight;  ///< scan poses: deg, mm; planes: deg, mm
  };
  std::vector<Residual> scan_poses, planes;
  struct ImuBin {
    double t_s, w_dps[3], a_ms2[3];
  };
  std::vector<ImuBin> imu;
  struct Direction {
    std::string dominant;
    double sigma_thresholds, share;
  };
  std::vector<Direction> directions;
  std::vector<Overlay> overlays;
};

/// Reads a results folder: results.yaml and filter_history.csv are
/// required, report_data/ is optional (has_report_data). Errors name the
/// file and, for a CSV, the line.
StatusOr<ReportData> ReadReportData(const std::string& dir);

}  // namespace lvicalib::report
