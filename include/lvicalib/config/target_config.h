// Kalibr target yaml. Supported: `target_type: checkerboard` with targetCols,
// targetRows (inner corners per row and per column), rowSpacingMeters,
// colSpacingMeters. `aprilgrid` and `circlegrid` are parsed and refused with
// a clear message.
//
// Board frame B (DESIGN.md section 2): origin at the first inner corner,
// x along a row of corners (targetCols of them, colSpacingMeters apart),
// y along a column (targetRows, rowSpacingMeters apart), z = x cross y.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "lvicalib/status.h"

namespace lvicalib {

struct CheckerboardTarget {
  std::string path;
  int cols = 0;                ///< inner corners along x
  int rows = 0;                ///< inner corners along y
  double col_spacing_m = 0.0;  ///< corner spacing along x
  double row_spacing_m = 0.0;  ///< corner spacing along y

  int NumCorners() const { return cols * rows; }
  /// Corner id = row * cols + col, at (col * col_spacing, row * row_spacing, 0) in B.
  Eigen::Vector3d CornerInBoard(int id) const {
    return Eigen::Vector3d((id % cols) * col_spacing_m, (id / cols) * row_spacing_m, 0.0);
  }
};

/// Loads and validates a target yaml.
StatusOr<CheckerboardTarget> LoadTargetConfig(const std::string& path);

}  // namespace lvicalib
