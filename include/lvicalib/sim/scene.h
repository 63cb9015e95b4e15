// The simulated room: walls/floor/ceiling (seen from inside), boxes,
// pillars, the board (a finite rectangle) and its stand, with ray casting.
//
// Board frame B (DESIGN.md section 2), as the target YAML defines it.
//  - Checkerboard: origin at the first inner corner, x along a row of
//    corners, y along a column, z = x cross y pointing away from the rig
//    (the printed side faces -z). With board yaw 0 the board faces the
//    room's -x: x_B = -y_W, y_B = -z_W, z_B = +x_W.
//  - AprilGrid: Kalibr's frame (target_config.h), origin at tag 0's lower
//    left corner, x to the right and y up on the print, z towards the rig:
//    x_B = -y_W, y_B = +z_W, z_B = -x_W at yaw 0.
#pragma once

#include <limits>
#include <vector>

#include "lvicalib/lie.h"
#include "lvicalib/sim/scenario.h"

namespace lvicalib::sim {

enum class SurfaceKind { kNone, kRoom, kBox, kPillar, kBoard, kStand };

/// What a point of the board frame's z = 0 plane shows.
enum class BoardRegion { kOff, kWhite, kBlack };

class Scene {
 public:
  explicit Scene(const Scenario& scenario);

  /// Nearest hit of the ray o + t d (d unit) with t > 1e-6; returns t, or
  /// +inf without a hit. `kind` (optional) tells what was hit.
  double Cast(const Vec3& o_W, const Vec3& d_W, SurfaceKind* kind = nullptr) const;

  const Pose& T_W_B() const { return T_W_B_; }
  /// The board's extent in B: [x_min, x_max] x [y_min, y_max] at z = 0.
  double board_x_min() const { return x_min_; }
  double board_x_max() const { return x_max_; }
  double board_y_min() const { return y_min_; }
  double board_y_max() const { return y_max_; }
  /// The board's four outer corners in W, in order around the rectangle.
  std::vector<Vec3> BoardOutline() const;
  /// Region of the board plane at (x, y) in B.
  BoardRegion RegionAt(double x, double y) const {
    if (x < x_min_ || x > x_max_ || y < y_min_ || y > y_max_) return BoardRegion::kOff;
    if (!tag_cells_.empty()) return AprilGridRegionAt(x, y);
    const double s = spacing_;
    if (x < -s || x >= cols_ * s || y < -s || y >= rows_ * s) return BoardRegion::kWhite;
    const int i = static_cast<int>(std::floor(x / s)) + 1;
    const int j = static_cast<int>(std::floor(y / s)) + 1;
    return ((i + j) % 2 == 0) ? BoardRegion::kBlack : BoardRegion::kWhite;
  }

 private:
  BoardRegion AprilGridRegionAt(double x, double y) const;

  SceneConfig cfg_;
  std::vector<std::vector<bool>> tag_cells_;  ///< AprilGrid: 10x10 cells per tag, row 0 at the top
  int tag_cols_ = 0, tag_rows_ = 0;
  double tag_size_ = 0, tag_gap_ = 0;
  Pose T_W_B_, T_B_W_;
  double x_min_, x_max_, y_min_, y_max_;
  double spacing_;
  int cols_, rows_;
  Vec3 stand_xy_;  // x, y of the pole axis; z unused
  double stand_radius_, stand_top_z_;
};

}  // namespace lvicalib::sim
