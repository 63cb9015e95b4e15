#include "lvicalib/calib/estimation_settings.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>

namespace lvicalib {
namespace {

// The text of a double that reads back to the same double: the shortest of
// 15, 16 or 17 significant digits that does.
std::string ExactText(double v) {
  char buf[40];
  for (int digits : {15, 16, 17}) {
    std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

// One tunable: how to read it from and write it into CalibrationOptions.
struct Tunable {
  std::string key;  ///< section.name
  std::string unit;
  std::string description;
  std::function<std::string(const CalibrationOptions&)> get;
  /// Parses `text` into the options; an error message (without the place) when it cannot.
  std::function<std::string(const std::string& text, CalibrationOptions*)> set;
};

// The range a number must lie in.
struct Range {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  ///< lo itself excluded
  std::string Describe() const {
    std::string s;
    if (std::isfinite(lo)) s += (lo_open ? "above " : "at least ") + ExactText(lo);
    if (std::isfinite(hi)) s += (s.empty() ? "at most " : " and at most ") + ExactText(hi);
    return s;
  }
  bool Holds(double v) const { return (lo_open ? v > lo : v >= lo) && v <= hi; }
};
const Range kPositive{0.0, std::numeric_limits<double>::infinity(), true};
const Range kNonNegative{0.0, std::numeric_limits<double>::infinity(), false};
const Range kProbability{0.0, 1.0, true};
const Range kAtLeastOne{1.0, std::numeric_limits<double>::infinity(), false};

bool ParseDouble(const std::string& text, double* out) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (errno != 0 || end != text.c_str() + text.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

template <typename Access>
Tunable Number(std::string key, std::string unit, std::string description, Range range, Access access) {
  Tunable t{std::move(key), std::move(unit), std::move(description), nullptr, nullptr};
  t.get = [access](const CalibrationOptions& o) { return ExactText(access(o)); };
  t.set = [access, range](const std::string& text, CalibrationOptions* o) -> std::string {
    double v = 0;
    if (!ParseDouble(text, &v)) return "should be a number, but is '" + text + "'";
    if (!range.Holds(v)) return "should be " + range.Describe() + ", but is " + text;
    access(*o) = v;
    return "";
  };
  return t;
}

template <typename Access>
Tunable Integer(std::string key, std::string unit, std::string description, Range range, Access access) {
  Tunable t{std::move(key), std::move(unit), std::move(description), nullptr, nullptr};
  t.get = [access](const CalibrationOptions& o) {
    return std::to_string(access(o));
  };
  t.set = [access, range](const std::string& text, CalibrationOptions* o) -> std::string {
    double v = 0;
    if (!ParseDouble(text, &v) || v != std::floor(v) || std::abs(v) > 1e9) {
      return "should be a whole number, but is '" + text + "'";
    }
    if (!range.Holds(v)) return "should be " + range.Describe() + ", but is " + text;
    access(*o) = static_cast<int>(v);
    return "";
  };
  return t;
}

template <typename Access>
Tunable Boolean(std::string key, std::string description, Access access) {
  Tunable t{std::move(key), "", std::move(description), nullptr, nullptr};
  t.get = [access](const CalibrationOptions& o) {
    return std::string(access(o) ? "true" : "false");
  };
  t.set = [access](const std::string& text, CalibrationOptions* o) -> std::string {
    if (text == "true") {
      access(*o) = true;
    } else if (text == "false") {
      access(*o) = false;
    } else {
      return "should be true or false, but is '" + text + "'";
    }
    return "";
  };
  return t;
}

// A name out of a list, stored as an enum.
template <typename Enum, typename Access>
Tunable Choice(std::string key, std::string description, std::vector<std::pair<std::string, Enum>> names,
               Access access) {
  Tunable t{std::move(key), "", std::move(description), nullptr, nullptr};
  t.get = [access, names](const CalibrationOptions& o) {
    const Enum v = access(o);
    for (const auto& [name, e] : names) {
      if (e == v) return name;
    }
    return std::string("?");
  };
  t.set = [access, names](const std::string& text, CalibrationOptions* o) -> std::string {
    std::string list;
    for (const auto& [name, e] : names) {
      if (name == text) {
        access(*o) = e;
        return "";
      }
      list += (list.empty() ? "" : " or ") + name;
    }
    return "should be " + list + ", but is '" + text + "'";
  };
  return t;
}

// The field `expr` of a CalibrationOptions, const or not.
#define LVICALIB_FIELD(expr) [](auto& o) -> decltype(auto) { return (o.expr); }

const std::vector<Tunable>& Tunables() {
  using PlaneModel = MeasurementModelOptions::PlaneNoiseModel;
  static const std::vector<Tunable> kTunables = {
      // calibrate.*
      Number("calibrate.camera_rate_hz", "Hz", "camera frames per second used (0: all)", kNonNegative,
             LVICALIB_FIELD(camera_rate_hz)),
      Integer("calibrate.min_accepted_frames", "frames", "fewer accepted frames: the camera cannot be calibrated",
              kAtLeastOne, LVICALIB_FIELD(min_accepted_frames)),
      Number("calibrate.pixel_sigma_px", "px", "corner noise; 0: from the detections", kNonNegative,
             LVICALIB_FIELD(pixel_sigma_px)),
      Number("calibrate.pixel_sigma_pnp_factor", "", "corner noise from the detections: this times the median PnP RMS",
             kPositive, LVICALIB_FIELD(pixel_sigma_pnp_factor)),
      Number("calibrate.min_pixel_sigma_px", "px", "the corner noise from the detections is at least this",
             kPositive, LVICALIB_FIELD(min_pixel_sigma_px)),
      Number("calibrate.initial_rotation_sigma_deg", "deg", "the hand-eye rotations' 1-sigma in the filter",
             kPositive, LVICALIB_FIELD(initial_rotation_sigma_deg)),
      Number("calibrate.initial_translation_sigma_m", "m", "the initial translations' 1-sigma without a rig prior",
             kPositive, LVICALIB_FIELD(initial_translation_sigma_m)),
      Number("calibrate.prior_agreement_sigmas", "sigma",
             "a rig prior this many sigma from the hand-eye rotation is refused", kPositive,
             LVICALIB_FIELD(prior_agreement_sigmas)),
      Number("calibrate.init_window_s", "s", "motion used for the LiDAR's hand-eye rotation and clock offset",
             kPositive, LVICALIB_FIELD(init_window_s)),
      Boolean("calibrate.fixed_time_offsets", "hold the clock offsets at their priors",
              LVICALIB_FIELD(fixed_time_offsets)),
      Number("calibrate.time_offset_sigma_s", "s", "the initial clock offsets' 1-sigma", kPositive,
             LVICALIB_FIELD(time_offset_sigma_s)),
      Number("calibrate.max_time_offset_s", "s", "clock offsets searched by rate correlation, either sign",
             kPositive, LVICALIB_FIELD(max_time_offset_s)),
      Number("calibrate.time_offset_step_s", "s", "the rate correlation's grid step", kPositive,
             LVICALIB_FIELD(time_offset_step_s)),
      Number("calibrate.hand_eye_min_angle_deg", "deg", "hand-eye pairs turn at least this far", kPositive,
             LVICALIB_FIELD(hand_eye.min_angle_deg)),
      Number("calibrate.hand_eye_min_singular_ratio", "", "hand-eye rotations span two axes: second/first at least",
             kProbability, LVICALIB_FIELD(hand_eye.min_singular_ratio)),
      Number("calibrate.hand_eye_min_gap_s", "s", "hand-eye pairs are at least this far apart", kPositive,
             LVICALIB_FIELD(hand_eye.min_gap_s)),
      // measurement.*
      Number("measurement.scan_covariance_scale", "", "the scan matcher's covariance times this", kPositive,
             LVICALIB_FIELD(filter.measurement.scan_covariance_scale)),
      Number("measurement.scan_rotation_floor_deg", "deg", "added to each scan pose's rotation 1-sigma",
             kNonNegative, LVICALIB_FIELD(filter.measurement.scan_rotation_floor_deg)),
      Number("measurement.scan_translation_floor_m", "m", "added to each scan pose's translation 1-sigma",
             kNonNegative, LVICALIB_FIELD(filter.measurement.scan_translation_floor_m)),
      Choice<PlaneModel>("measurement.plane_noise_model", "board-plane noise model",
                         {{"independent", PlaneModel::kIndependent}, {"coupled", PlaneModel::kCoupled}},
                         LVICALIB_FIELD(filter.measurement.plane_noise_model)),
      Number("measurement.lidar_plane_angle_deg", "deg", "LiDAR board-plane tilt floor", kNonNegative,
             LVICALIB_FIELD(filter.measurement.lidar_plane_angle_deg)),
      Number("measurement.lidar_plane_distance_m", "m", "LiDAR board-plane distance floor", kNonNegative,
             LVICALIB_FIELD(filter.measurement.lidar_plane_distance_m)),
      Number("measurement.camera_plane_angle_deg", "deg", "camera board-plane tilt floor", kNonNegative,
             LVICALIB_FIELD(filter.measurement.camera_plane_angle_deg)),
      Number("measurement.camera_plane_distance_m", "m", "camera board-plane distance floor", kNonNegative,
             LVICALIB_FIELD(filter.measurement.camera_plane_distance_m)),
      Number("measurement.plane_image_window_s", "s", "a sweep's board plane needs an accepted image this near",
             kPositive, LVICALIB_FIELD(filter.measurement.plane_image_window_s)),
      Number("measurement.board_plane_margin_m", "m", "board-plane search: margin around the predicted board",
             kNonNegative, LVICALIB_FIELD(filter.measurement.board_plane.margin_m)),
      Number("measurement.board_plane_band_m", "m", "board-plane search: +- distance from the predicted plane",
             kPositive, LVICALIB_FIELD(filter.measurement.board_plane.band_m)),
      Number("measurement.board_plane_ransac_sigmas", "sigma_n", "board-plane RANSAC inlier distance", kPositive,
             LVICALIB_FIELD(filter.measurement.board_plane.ransac_sigmas)),
      Integer("measurement.board_plane_ransac_iterations", "", "board-plane RANSAC iterations", kAtLeastOne,
              LVICALIB_FIELD(filter.measurement.board_plane.ransac_iterations)),
      Number("measurement.board_plane_refit_sigmas", "sigma", "board-plane refit inlier band", kPositive,
             LVICALIB_FIELD(filter.measurement.board_plane.refit_sigmas)),
      Boolean("measurement.board_plane_trim_to_outline",
              "board-plane search: the last fit only on the inliers within the board's outline (not its stand)",
              LVICALIB_FIELD(filter.measurement.board_plane.trim_to_outline)),
      Integer("measurement.board_plane_min_inliers", "points", "a board plane needs this many inliers", kAtLeastOne,
              LVICALIB_FIELD(filter.measurement.board_plane.min_inliers)),
      Number("measurement.board_plane_max_angle_deg", "deg", "fitted against predicted board normal, at most",
             kPositive, LVICALIB_FIELD(filter.measurement.board_plane.max_angle_deg)),
      Number("measurement.board_plane_min_coverage", "", "inlier extent over board size, at least", kProbability,
             LVICALIB_FIELD(filter.measurement.board_plane.min_coverage)),
      // filter.*
      Number("filter.start_pixel_sigma_px", "px", "corner noise at least this until T_I_C's translation settles",
             kPositive, LVICALIB_FIELD(filter.start_pixel_sigma)),
      Number("filter.settled_translation_m", "m", "T_I_C's translation 1-sigma that counts as settled", kPositive,
             LVICALIB_FIELD(filter.settled_translation_m)),
      Number("filter.gate_probability", "", "innovation gate: the chi-square quantile of this probability",
             kProbability, LVICALIB_FIELD(filter.gate_probability)),
      Integer("filter.scan_noise_block", "updates", "scan updates between covariance-matching steps (0: off)",
              kNonNegative, LVICALIB_FIELD(filter.scan_noise_block)),
      Number("filter.scan_covariance_scale", "", "the filter's scan poses: the measurement model's covariance times this",
             kPositive, LVICALIB_FIELD(filter.scan_covariance_scale)),
      Number("filter.scan_rotation_floor_deg", "deg", "the filter's scan poses: added to the rotation 1-sigma",
             kNonNegative, LVICALIB_FIELD(filter.scan_rotation_floor_deg)),
      Number("filter.scan_translation_floor_m", "m", "the filter's scan poses: added to the translation 1-sigma",
             kNonNegative, LVICALIB_FIELD(filter.scan_translation_floor_m)),
      Boolean("filter.model_odometry_drift", "the odometry's drift as a filter state",
              LVICALIB_FIELD(filter.model_odometry_drift)),
      Choice<ExtrinsicEkf::ScanReference>("filter.scan_reference", "the sweep each scan pose is measured from",
                                          {{"last_keyframe_once_gated", ExtrinsicEkf::ScanReference::kLastKeyframeOnceGated},
                                           {"last_keyframe", ExtrinsicEkf::ScanReference::kLastKeyframe},
                                           {"first", ExtrinsicEkf::ScanReference::kFirstScan}},
                                          LVICALIB_FIELD(filter.scan_reference)),
      Number("filter.initial_attitude_deg", "deg", "P0: attitude 1-sigma (camera modes)", kPositive,
             LVICALIB_FIELD(filter.initial_attitude_deg)),
      Number("filter.initial_position_m", "m", "P0: position 1-sigma (camera modes)", kPositive,
             LVICALIB_FIELD(filter.initial_position_m)),
      Number("filter.initial_velocity_still_mps", "m/s", "P0: velocity 1-sigma starting still", kPositive,
             LVICALIB_FIELD(filter.initial_velocity_still_mps)),
      Number("filter.initial_velocity_moving_mps", "m/s", "P0: velocity 1-sigma starting in motion", kPositive,
             LVICALIB_FIELD(filter.initial_velocity_moving_mps)),
      Number("filter.initial_gravity_deg", "deg", "P0: gravity direction 1-sigma", kPositive,
             LVICALIB_FIELD(filter.initial_gravity_deg)),
      Number("filter.initial_gyro_bias_radps", "rad/s", "P0: gyro bias 1-sigma about the still start's", kPositive,
             LVICALIB_FIELD(filter.initial_gyro_bias_radps)),
      Number("filter.initial_accel_bias_mps2", "m/s^2", "P0: accelerometer bias 1-sigma", kPositive,
             LVICALIB_FIELD(filter.initial_accel_bias_mps2)),
      Number("filter.gauge_sigma", "rad, m", "P0: the LiDAR-IMU mode's gauge prior", kPositive,
             LVICALIB_FIELD(filter.gauge_sigma)),
      Number("filter.min_node_gap_s", "s", "measurements closer than this share a batch node", kPositive,
             LVICALIB_FIELD(filter.min_node_gap_s)),
      // batch.*
      Integer("batch.max_outer_iterations", "", "re-deskew, re-match and re-solve at most this often", kAtLeastOne,
              LVICALIB_FIELD(batch_options.max_outer_iterations)),
      Number("batch.loss_scale_sigma", "sigma", "robust-loss scale of the scan poses and planes", kPositive,
             LVICALIB_FIELD(batch_options.loss_scale_sigma)),
      Boolean("batch.estimate_family_noise", "re-estimate the LiDAR families' noise from the residuals",
              LVICALIB_FIELD(batch_options.estimate_family_noise)),
      Integer("batch.max_correlation_lag", "sweeps", "the scan poses' correlation inflation sums this many lags",
              kNonNegative, LVICALIB_FIELD(batch_options.max_correlation_lag)),
      Boolean("batch.noise_over_redundancy", "variance components over each family's redundancy, not its rows",
              LVICALIB_FIELD(batch_options.noise_over_redundancy)),
      Number("batch.scan_covariance_scale", "", "the batch's scan poses: the measurement model's covariance times this",
             kPositive, LVICALIB_FIELD(batch_options.scan_covariance_scale)),
      Number("batch.scan_rotation_floor_deg", "deg", "the batch's scan poses: added to the rotation 1-sigma",
             kNonNegative, LVICALIB_FIELD(batch_options.scan_rotation_floor_deg)),
      Number("batch.scan_translation_floor_m", "m", "the batch's scan poses: added to the translation 1-sigma",
             kNonNegative, LVICALIB_FIELD(batch_options.scan_translation_floor_m)),
      Number("batch.min_scan_noise_scale", "", "the batch's estimated scan-pose variance scale never goes below this",
             kPositive, LVICALIB_FIELD(batch_options.min_scan_noise_scale)),
      Choice<ScanPoseReference>("batch.scan_pose_reference", "the scan-pose factors' reference sweep",
                                {{"first", ScanPoseReference::kFirstScan},
                                 {"previous", ScanPoseReference::kPreviousScan}},
                                LVICALIB_FIELD(batch_options.scan_pose_reference)),
      Choice<RematchMap>("batch.rematch_map", "the re-matching's map",
                         {{"odometry", RematchMap::kOdometry},
                          {"trajectory", RematchMap::kTrajectory},
                          {"trajectory_in_joint", RematchMap::kTrajectoryInJoint}},
                         LVICALIB_FIELD(batch_options.rematch_map)),
      Boolean("batch.scan_pose_drift", "the map's drift a state per sweep, its noise fitted to the scan-pose residuals",
              LVICALIB_FIELD(batch_options.scan_pose_drift)),
      Number("batch.noise_scale_tolerance", "", "a noise scale moved by less than this fraction: no extra solve",
             kPositive, LVICALIB_FIELD(batch_options.noise_scale_tolerance)),
      Number("batch.max_offset_change_s", "s", "the batch moves a clock offset at most this far from the filter's",
             kPositive, LVICALIB_FIELD(batch_options.max_offset_change_s)),
      Number("batch.outer_tolerance_deg", "deg", "outer iterations stop when the extrinsics turn less", kPositive,
             LVICALIB_FIELD(batch_options.outer_tolerance_deg)),
      Number("batch.outer_tolerance_m", "m", "... and move less", kPositive,
             LVICALIB_FIELD(batch_options.outer_tolerance_m)),
      Number("batch.reintegrate_gyro_bias", "rad/s", "re-integrate when a node's gyro bias moved further", kPositive,
             LVICALIB_FIELD(batch_options.reintegrate_gyro_bias)),
      Number("batch.reintegrate_accel_bias", "m/s^2", "re-integrate when a node's accelerometer bias moved further",
             kPositive, LVICALIB_FIELD(batch_options.reintegrate_accel_bias)),
      Number("batch.function_tolerance", "", "Ceres: relative cost change that ends a solve", kPositive,
             LVICALIB_FIELD(batch_options.function_tolerance)),
      Number("batch.parameter_tolerance", "", "Ceres: relative step that ends a solve", kPositive,
             LVICALIB_FIELD(batch_options.parameter_tolerance)),
      Number("batch.weak_rotation_deg", "deg", "a rotation direction with a larger 1-sigma is reported weak",
             kPositive, LVICALIB_FIELD(batch_options.weak_rotation_deg)),
      Number("batch.weak_translation_m", "m", "a translation direction with a larger 1-sigma is reported weak",
             kPositive, LVICALIB_FIELD(batch_options.weak_translation_m)),
      // matcher.*
      Number("matcher.plane_cell_m", "m", "smallest voxel-plane map cell", kPositive,
             LVICALIB_FIELD(matcher.plane_cell_m)),
      Number("matcher.min_inlier_fraction", "", "matched share needed, against the first sweep's", kProbability,
             LVICALIB_FIELD(matcher.min_inlier_fraction)),
      Integer("matcher.max_iterations", "", "solver iterations per match", kAtLeastOne,
              LVICALIB_FIELD(matcher.max_iterations)),
      Number("matcher.keyframe_distance_m", "m", "a scan becomes a keyframe past this motion", kPositive,
             LVICALIB_FIELD(matcher.keyframe_distance_m)),
      Number("matcher.keyframe_angle_deg", "deg", "... or this rotation", kPositive,
             LVICALIB_FIELD(matcher.keyframe_angle_deg)),
      Number("matcher.flat_ratio", "", "a cell is a plane when lambda_min < this lambda_mid", kProbability,
             LVICALIB_FIELD(matcher.flat_ratio)),
      Number("matcher.min_cell_sigmas", "sigma_n", "plane cells are at least this many point sigmas wide", kPositive,
             LVICALIB_FIELD(matcher.min_cell_sigmas)),
      Number("matcher.flat_thickness_sigmas", "sigma_n", "a cell this thin (in point sigmas) is flat", kPositive,
             LVICALIB_FIELD(matcher.flat_thickness_sigmas)),
      Number("matcher.min_extent_ratio", "", "a flat cell is this many times more extended than thick", kPositive,
             LVICALIB_FIELD(matcher.min_extent_ratio)),
      Number("matcher.gate_sigmas", "sigma_n", "residual gate, never below this many point sigmas", kPositive,
             LVICALIB_FIELD(matcher.gate_sigmas)),
      Number("matcher.huber_sigmas", "sigma_n", "Huber's scale in point sigmas", kPositive,
             LVICALIB_FIELD(matcher.huber_sigmas)),
      Number("matcher.max_fitness_sigmas", "", "fitness limit in units of the residual scale", kPositive,
             LVICALIB_FIELD(matcher.max_fitness_sigmas)),
      Number("matcher.max_fitness_m2", "m^2", "fitness allowance for what is not noise", kNonNegative,
             LVICALIB_FIELD(matcher.max_fitness_m2)),
      Integer("matcher.min_inliers", "points", "a match needs this many inliers", kAtLeastOne,
              LVICALIB_FIELD(matcher.min_inliers)),
      Number("matcher.max_jump_m", "m", "a match further than this from the prediction is refused", kPositive,
             LVICALIB_FIELD(matcher.max_jump_m)),
      Number("matcher.max_jump_deg", "deg", "... or turned further", kPositive, LVICALIB_FIELD(matcher.max_jump_deg)),
      // still.*
      Number("still.spread_sigmas", "sigma", "still while the IMU's spread is within this many noise sigmas",
             kPositive, LVICALIB_FIELD(still.spread_sigmas)),
      Number("still.gyro_spread", "rad/s", "still-start gyro spread allowance", kPositive,
             LVICALIB_FIELD(still.gyro_spread)),
      Number("still.accel_spread", "m/s^2", "still-start accelerometer spread allowance", kPositive,
             LVICALIB_FIELD(still.accel_spread)),
      Number("still.min_duration_s", "s", "a shorter still start is none", kPositive,
             LVICALIB_FIELD(still.min_duration_s)),
      Number("still.max_gravity_relative_error", "", "the still start's |a| may differ from gravity by this fraction",
             kPositive, LVICALIB_FIELD(still.max_gravity_relative_error)),
      // quality.*
      Number("quality.max_gated_share", "", "a family's gated share above which the run is suspect", kProbability,
             LVICALIB_FIELD(quality.max_gated_share)),
      Number("quality.max_whitened_rms", "sigma", "a family's whitened batch RMS above which the run is suspect",
             kPositive, LVICALIB_FIELD(quality.max_whitened_rms)),
      Number("quality.max_filter_smoother_sigmas", "sigma", "|smoothed - filtered| above which the run is suspect",
             kPositive, LVICALIB_FIELD(quality.max_filter_smoother_sigmas)),
      Number("quality.max_residual_bias_sigmas", "sigma",
             "a family's shared whitened residual bias, in sigmas of its mean, above which the run is suspect",
             kPositive, LVICALIB_FIELD(quality.max_residual_bias_sigmas)),
      Number("quality.max_plane_distance_slope_sigmas", "sigma",
             "the planes' distance residual's slope against the board's distance (a board size or LiDAR range "
             "scale error), in its standard errors, above which the run is suspect",
             kPositive, LVICALIB_FIELD(quality.max_plane_distance_slope_sigmas)),
  };
  return kTunables;
}

#undef LVICALIB_FIELD

}  // namespace

std::vector<EstimationSettingValue> ListEstimationSettings(const CalibrationOptions& options) {
  std::vector<EstimationSettingValue> out;
  for (const Tunable& t : Tunables()) out.push_back({t.key, t.get(options), t.unit, t.description});
  return out;
}

Status ApplyEstimationSettings(const std::vector<RigSetting>& settings, CalibrationOptions* options) {
  for (const RigSetting& s : settings) {
    const Tunable* found = nullptr;
    for (const Tunable& t : Tunables()) {
      if (t.key == s.key) found = &t;
    }
    if (found == nullptr) {
      // The keys of its section, or, for an unknown section, the sections.
      const std::string section = s.key.substr(0, s.key.find('.'));
      std::string keys, sections;
      std::string last;
      for (const Tunable& t : Tunables()) {
        const std::string ts = t.key.substr(0, t.key.find('.'));
        if (ts == section) keys += (keys.empty() ? "" : ", ") + t.key.substr(t.key.find('.') + 1);
        if (ts != last) sections += (sections.empty() ? "" : ", ") + ts;
        last = ts;
      }
      const bool known_section = !keys.empty() && s.key.find('.') != std::string::npos;
      return Status::Error(s.where + ": unknown estimation setting '" + s.key + "' (" +
                           (known_section ? "known in " + section + ": " + keys : "sections: " + sections) + ")");
    }
    const std::string why = found->set(s.value, options);
    if (!why.empty()) return Status::Error(s.where + ": " + why);
  }
  return Status::Ok();
}

std::string FormatEstimationSettingsYaml(const std::vector<EstimationSettingValue>& values, int indent) {
  const std::string pad(indent, ' ');
  std::string out, section;
  for (const auto& v : values) {
    const size_t dot = v.key.find('.');
    const std::string sec = v.key.substr(0, dot), name = v.key.substr(dot + 1);
    if (sec != section) {
      out += pad + sec + ":\n";
      section = sec;
    }
    out += pad + "  " + name + ": " + v.value;
    if (!v.unit.empty()) out += "  # " + v.unit;
    out += "\n";
  }
  return out;
}

}  // namespace lvicalib
