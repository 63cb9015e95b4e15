// Board corner detection in one image (OpenCV and libapriltag behind this
// header), each corner with its id in the target (target_config.h).
//
// AprilGrid (Kalibr's): the tags are coded, so the ids come from the codes;
// any options.aprilgrid.min_tags tags or more make a detection, and the
// corners of the tags seen are returned (aprilgrid_detector.h).
//
// Checkerboard: the full board only, corner id = row * cols + col at
// (col * spacing, row * spacing, 0) in B, the board's z axis pointing away
// from the camera. On a board with cols + rows even the colours cannot fix
// the 180-degree turn (order_resolved false): board_order.h resolves it
// across frames.
//
// OpenCV returns the grid in one of several orders (any start corner, either
// handedness). The order is fixed in two steps: (1) handedness: seen from the
// camera, B's x and y axes must turn clockwise in the image (v down), so a
// mirrored order is reversed row by row; (2) the 180-degree turn: the square
// diagonally before corner 0, at (-s/2, -s/2) in B, is black by this
// project's convention. Step 2 needs a board whose 180-degree turn swaps the
// square colours, i.e. cols + rows odd; on other boards the order stays
// ambiguous and the detection says so (order_resolved false), and
// board_order.h resolves it across frames (square boards, which also look
// the same turned by 90 degrees, are refused for calibration).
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

struct AprilGridOptions {
  /// A frame counts when at least this many tags are found (Kalibr's
  /// minimum, too: 4 tags, 16 corners, fix a board pose well).
  int min_tags = 4;
  /// libapriltag's first quad search runs on the image decimated by this
  /// factor. 1.5 is libapriltag's averaging decimation (3x3 pixels to 2x2);
  /// its integer factors subsample, which aliases the junctions between the
  /// tags and the corner squares. Measured on the 1600x1200 frames of
  /// configs/sim/aprilgrid.yaml (tags found of those in view, time of the
  /// pass on one core): 100 % in 14 ms at 1.5, 92 % in 38 ms at 2, 73 % in
  /// 17 ms at 3, 61 % in 11 ms at 4, 100 % in ~90 ms at 1. A pass at half
  /// the factor while the grid is incomplete and the tags found are smaller
  /// than min_tag_side_px_per_decimation times the factor, or fewer than
  /// min_tags (but at least one) were found; down to 1.
  float quad_decimate = 1.5f;
  /// A tag is 12 cells wide with its white ring (two border bits each side,
  /// 6 data bits); the quad search needs about one decimated pixel a cell.
  /// Measured at decimation 4 on a rendered grid: 47 px tags all found
  /// (11.75 decimated px), 30 px tags 13 of 36 (7.5): 10 decimated px a
  /// tag side.
  double min_tag_side_px_per_decimation = 10.0;
  /// Exponent of the tone curve 255 (v / 255)^gamma applied before the quad
  /// search (aprilgrid_detector.cc says why). 0.5, measured on a 6x6 grid
  /// at 1600x1200: 36 of 36 tags at decimation 1, 2 and 4, against 25, 33
  /// and 33 without it (1.0).
  double tone_gamma = 0.5;
  /// Bit errors corrected in decoding (libapriltag's default; tag36h11's
  /// minimum distance of 11 keeps false codes at ~1e-9 a quad).
  int max_bits_corrected = 2;
  /// cornerSubPix half window: this fraction of the room around a corner
  /// that holds no other edge (the smaller of the tag's two-bit border, 0.2
  /// of its side, and the corner square, tagSpacing of its side), at most
  /// max_subpix_half_window_px.
  double subpix_window_fraction = 0.8;
  int max_subpix_half_window_px = 15;
  /// A refined corner further than this from libapriltag's corner drops its
  /// tag (libapriltag's edge-fitted corners are within ~1 px).
  double max_subpix_shift_px = 3.0;
};

struct BoardDetectorOptions {
  AprilGridOptions aprilgrid;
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
  /// The corners found, ids ascending: all NumCorners() of a checkerboard,
  /// the corners of the tags seen on an AprilGrid.
  std::vector<Eigen::Vector2d> corners_px;
  std::vector<int> corner_ids;  ///< the target's corner id of each
  int tags = 0;                 ///< AprilGrid: tags found
  bool order_resolved = false;  ///< false on checkerboards with cols + rows even
};

/// Is the corner order of this board fixed (an AprilGrid's codes, or a
/// checkerboard's colours: cols + rows odd, cols != rows)? If not, `why`
/// says what goes wrong.
bool BoardOrderIsUnambiguous(const BoardTarget& target, std::string* why);

class BoardDetector {
 public:
  BoardDetector(const BoardTarget& target, const CameraModel& camera,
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
