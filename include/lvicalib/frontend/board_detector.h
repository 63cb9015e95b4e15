// Checkerboard corner detection in one image (OpenCV behind this header),
// with the corners ordered like the board frame B of DESIGN.md section 2:
// corner id = row * cols + col at (col * spacing, row * spacing, 0) in B, the
// board's z axis pointing away from the camera.
//
// OpenCV returns the grid in one of several orders (any start corner, either
// handedness). The order is fixed in two steps: (1) handedness: seen from the
// camera, B's x and y axes must turn clockwise in the image (v down), so a
// mirrored order is reversed row by row; (2) the 180-degree turn: the square
// diagonally before corner 0, at (-s/2, -s/2) in B, is black by this
// project's convention. Step 2 needs a board whose 180-degree turn swaps the
// square colours, i.e. cols + rows odd; on other boards the order stays
// ambiguous and the detection says so (the calibration refuses such boards).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lvicalib/camera_model.h"
#include "lvicalib/config/target_config.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

enum class CornerMethod {
  /// cv::findChessboardCornersSB with CALIB_CB_ACCURACY (+ cornerSubPix when
  /// downscaled). Measured on the default suite: as accurate as kClassic and
  /// ~50x slower (455 ms a 1600x1200 frame).
  kSectorBased,
  /// cv::findChessboardCorners (plain threshold), falling back to the SB
  /// detector on a <= 640 px copy, then cv::cornerSubPix at full resolution.
  /// The default: 0.03 px corner RMS, ~8 ms a 1600x1200 frame.
  kClassic,
};

struct BoardDetectorOptions {
  CornerMethod method = CornerMethod::kClassic;
  /// Detection runs on a copy downscaled to at most this width (the corners
  /// are then refined at full resolution); 0: never downscale.
  int detection_max_width = 1000;
};

enum class DetectionOutcome {
  kDetected,
  kNoBoard,        ///< the detector found no full board
  kOrderUnknown,   ///< found, but the square colours did not fix the order
  kPoseFailed,     ///< found, but no board pose fits the corners
};
std::string DetectionOutcomeName(DetectionOutcome outcome);

struct BoardDetection {
  DetectionOutcome outcome = DetectionOutcome::kNoBoard;
  std::vector<Eigen::Vector2d> corners_px;  ///< by corner id, all NumCorners() of them
  bool order_resolved = false;  ///< false on boards with cols + rows even
};

/// Is the corner order of this board fixed by its colours (cols + rows odd,
/// cols != rows)? If not, `why` says what goes wrong.
bool BoardOrderIsUnambiguous(const CheckerboardTarget& target, std::string* why);

class BoardDetector {
 public:
  BoardDetector(const CheckerboardTarget& target, const CameraModel& camera,
                const BoardDetectorOptions& options);
  ~BoardDetector();
  BoardDetector(BoardDetector&&) noexcept;

  /// Detects the board in an 8-bit gray image (16-bit is scaled down).
  BoardDetection Detect(const Image& gray) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvicalib
