// Kalibr target yaml. Supported:
//  - `target_type: checkerboard` with targetCols, targetRows (inner corners
//    per row and per column), rowSpacingMeters, colSpacingMeters;
//  - `target_type: aprilgrid` with tagCols, tagRows, tagSize (edge to edge of
//    a tag's black square, m), tagSpacing (gap between tags / tagSize) and an
//    optional codeOffset (the tag36h11 id of tag 0; 0 when absent).
// `circlegrid` is parsed and refused with a clear message.
//
// Board frame B (DESIGN.md section 2).
//  - Checkerboard: origin at the first inner corner, x along a row of corners
//    (targetCols of them, colSpacingMeters apart), y along a column
//    (targetRows, rowSpacingMeters apart), z = x cross y (away from the
//    camera: the detector orders the corners so).
//  - AprilGrid: Kalibr's target frame. Tag 0 at the origin, tags numbered
//    along x first; seen on the printed side x is to the right and y up, so
//    z = x cross y points out of the print, towards the camera. Corners are
//    Kalibr's: a (2 tagCols) x (2 tagRows) grid, id = r * 2 tagCols + c at
//      x = (c / 2) (1 + tagSpacing) tagSize + (c % 2) tagSize,
//      y = (r / 2) (1 + tagSpacing) tagSize + (r % 2) tagSize,
//    so tag k has the corners b, b + 1, b + 2 tagCols + 1, b + 2 tagCols with
//    b = (k / tagCols) 4 tagCols + (k % tagCols) 2: its lower left, lower
//    right, upper right and upper left corner.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lvicalib/status.h"

namespace lvicalib {

enum class TargetType { kCheckerboard, kAprilGrid };

struct BoardTarget {
  std::string path;
  TargetType type = TargetType::kCheckerboard;
  /// The corner grid: the checkerboard's inner corners, or the AprilGrid's
  /// 2 tagCols x 2 tagRows tag corners.
  int cols = 0;                ///< corners along x
  int rows = 0;                ///< corners along y
  double col_spacing_m = 0.0;  ///< checkerboard: corner spacing along x
  double row_spacing_m = 0.0;  ///< checkerboard: corner spacing along y
  // AprilGrid only.
  int tag_cols = 0;
  int tag_rows = 0;
  double tag_size_m = 0.0;  ///< edge to edge of a tag's black square
  double tag_spacing = 0.0; ///< gap between two tags over tag_size_m
  int code_offset = 0;      ///< tag36h11 id of tag 0

  bool IsAprilGrid() const { return type == TargetType::kAprilGrid; }
  int NumCorners() const { return cols * rows; }
  int NumTags() const { return tag_cols * tag_rows; }
  /// Position of corner `id` in B (formulas above).
  Eigen::Vector3d CornerInBoard(int id) const {
    const int c = id % cols, r = id / cols;
    if (type == TargetType::kAprilGrid) {
      const double pitch = (1.0 + tag_spacing) * tag_size_m;
      return Eigen::Vector3d((c / 2) * pitch + (c % 2) * tag_size_m, (r / 2) * pitch + (r % 2) * tag_size_m, 0.0);
    }
    return Eigen::Vector3d(c * col_spacing_m, r * row_spacing_m, 0.0);
  }
  /// The corner ids of tag k (0-based, without the code offset): lower left,
  /// lower right, upper right, upper left.
  std::array<int, 4> TagCorners(int k) const {
    const int b = (k / tag_cols) * 2 * cols + (k % tag_cols) * 2;
    return {b, b + 1, b + cols + 1, b + cols};
  }
  /// The printed pattern's own outline in B, [x_min, x_max, y_min, y_max]:
  /// the outer squares of a checkerboard, or an AprilGrid's tags with the
  /// small corner squares (tagSpacing tagSize) around them.
  std::array<double, 4> PatternExtent() const;
  /// One line naming the target, e.g. "aprilgrid 6x6 tags of 0.088 m".
  std::string Describe() const;
};

/// Loads and validates a target yaml.
StatusOr<BoardTarget> LoadTargetConfig(const std::string& path);

}  // namespace lvicalib
