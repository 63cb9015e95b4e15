// The information bound at the truth (internal to lvicalib_calib): the
// batch problem rebuilt on a simulation's true states (InformationBound in
// lvicalib/calib/batch_refinement.h says what it is and is not).
#pragma once

#include <vector>

#include "batch_state.h"
#include "lvicalib/calib/batch_refinement.h"
#include "lvicalib/calib/measurement_models.h"
#include "lvicalib/config/ground_truth.h"

namespace lvicalib {

// `nodes` and `obs`: those of the batch's final solve (their times, frames
// and sweeps; their states are replaced by the truth's). `dt_*_placed`: the
// clock offsets the nodes were placed with (the filter's). `truth` must
// have its trajectory.
InformationBound BoundAtTruth(const CalibrationData& d, CalibrationMode mode, const BatchOptions& options,
                              const MeasurementModelOptions& measurement, const std::vector<TrajectoryNode>& nodes,
                              const Observations& obs, double dt_I_C_placed_s, double dt_I_L_placed_s,
                              const GroundTruth& truth);

}  // namespace lvicalib
