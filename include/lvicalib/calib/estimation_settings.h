// Every estimation tunable of CalibrationOptions by name, with its unit:
// what the rig YAML's `estimation:` block may set, and what results.yaml
// echoes so that a run can be reproduced from its output.
//
// The names are section.key, the sections the option structs that hold the
// values:
//   calibrate.*    CalibrationOptions itself (camera rate, corner noise,
//                  initial sigmas, clock-offset search, ...)
//   measurement.*  MeasurementModelOptions (scan-pose and plane noise)
//   filter.*       FilterRunOptions (gate, P0, covariance matching, ...)
//   batch.*        BatchOptions (outer iterations, noise re-estimation,
//                  Ceres tolerances, ...)
//   matcher.*      ScanMatcherOptions (gates, Huber, minimum inliers, ...)
//   still.*        StillStartOptions (still-start thresholds)
//   quality.*      QualityOptions (the checks that mark a run suspect)
// In a rig YAML they nest as maps:
//   estimation:
//     filter:
//       gate_probability: 0.9999
//     matcher:
//       min_inliers: 50
// `lvicalib calibrate` applies the block over the defaults, then the flags
// given on the command line over it.
#pragma once

#include <string>
#include <vector>

#include "lvicalib/calib/calibrate.h"
#include "lvicalib/config/rig_config.h"

namespace lvicalib {

/// One tunable's name, value as text (numbers so that they read back to the
/// same double), unit, and a sentence on what it does.
struct EstimationSettingValue {
  std::string key, value, unit, description;
};

/// Every tunable with its value in `options`, in a fixed order (by section).
std::vector<EstimationSettingValue> ListEstimationSettings(const CalibrationOptions& options);

/// Sets the rig YAML's values in `options`. An unknown key, a value of the
/// wrong type or out of its range is an error naming the setting's place in
/// the file (RigSetting::where) and, for an unknown key, the section's keys.
Status ApplyEstimationSettings(const std::vector<RigSetting>& settings, CalibrationOptions* options);

/// The `estimation:` block for a YAML file (results.yaml; the same form a
/// rig YAML takes), indented by `indent` spaces, a comment with the unit
/// beside each value.
std::string FormatEstimationSettingsYaml(const std::vector<EstimationSettingValue>& values, int indent);

}  // namespace lvicalib
