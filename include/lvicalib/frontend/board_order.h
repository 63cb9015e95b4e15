// The 180-degree ambiguity of a checkerboard with cols + rows even (and
// cols != rows), resolved across frames (DESIGN.md section 7). Such a board
// looks the same turned by 180 degrees about its normal, so one frame's
// corners fix the order only up to that turn: corner id i or
// NumCorners() - 1 - i, the board pose T_C_B or T_C_B F with
//   F = (Rz(pi), c),  c = ((cols - 1) col_spacing, (rows - 1) row_spacing, 0).
//
// The board stands still, so between two frames j and k the camera turns by
// R_Cj_Ck = R_Cj_B R_Ck_B^T, whose angle equals the IMU's turn between the
// two stamps whatever the extrinsic is (R_Cj_Ck = R_C_I R_Ij_Ik R_I_C). For
// each frame in time order, both orders are compared with the last resolved
// frame: each candidate's angle error |angle(R_Cj_Ck) - angle_IMU|. The wrong
// order adds a half turn about the board's normal, about 180 degrees at the
// frame rates in use. The smaller error wins when the two differ by more
// than margin_sigmas times the combined sigma of the comparison (the IMU
// angle's and both board poses' rotation sigmas); otherwise the frame is
// refused (kOrderUnknown) and the next one is compared with the same
// reference. Without the IMU, a bound on the camera's rate decides
// (options below). The first frame's order (the detector's) defines B.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "lvicalib/config/target_config.h"
#include "lvicalib/frontend/camera_frontend.h"

namespace lvicalib {

struct BoardOrderOptions {
  /// A decision needs the two candidates' errors to differ by this many
  /// combined sigmas (5: a wrong call once in 3.5 million comparisons of
  /// Gaussian errors).
  double margin_sigmas = 5.0;
  /// Without the IMU's angle, the camera's turn between two frames is at
  /// most max_rate_radps times the time between them, and the wrong order's
  /// at least pi minus that: the smaller angle wins while the bound stays
  /// under pi / 2 (with margin_sigmas of the poses' sigmas), else the frame
  /// is refused. 2 pi rad/s, a turn a second, beyond hand-held motion:
  /// frames up to ~0.25 s apart can be called.
  double max_rate_radps = 2.0 * 3.14159265358979323846;
};

/// The IMU's rotation angle between two camera stamps (rad) and its sigma
/// (rad), or nullopt where it is not known.
struct ImuAngle {
  double angle_rad = 0.0;
  double sigma_rad = 0.0;
};
using ImuAngleFn = std::function<std::optional<ImuAngle>(int64_t t0_ns, int64_t t1_ns)>;

struct BoardOrderSummary {
  int frames = 0;   ///< accepted frames whose order needed resolving
  int flipped = 0;  ///< turned to the first frame's order
  int refused = 0;  ///< too close to call: kOrderUnknown
  std::string Describe() const;
};

/// Resolves the order of the accepted frames with order_resolved false (in
/// place, frames sorted by stamp): turned frames get the corners in the
/// other order and T_C_B F with its covariance carried over; refused frames
/// become kOrderUnknown. `imu_angle` may be empty.
BoardOrderSummary ResolveBoardOrder(const BoardTarget& target, const ImuAngleFn& imu_angle,
                                    const BoardOrderOptions& options, std::vector<CameraFrame>* frames);

}  // namespace lvicalib
