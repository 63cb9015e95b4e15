// Kalibr AprilGrid detection in one 8-bit gray image (libapriltag behind
// this header). Internal to the camera front-end: BoardDetector dispatches
// here for `target_type: aprilgrid`.
//
// Kalibr prints tag36h11 with a black border two bits wide (its
// createTargetPDF.py, borderBits = 2), which the stock tag36h11 family of
// AprilTag 3 (one bit) does not decode. The detector uses a copy of
// libapriltag's tag36h11 with the border widened by one bit on each side:
// width_at_border and total_width + 2, every bit position + 1. The codes and
// their layout stay libapriltag's.
//
// Corners: libapriltag's p[0..3] are the tag's lower left, lower right, upper
// right and upper left corner as printed, which are Kalibr's corners
// b, b + 1, b + 2 tagCols + 1, b + 2 tagCols (target_config.h). Each is an
// X-junction of the tag's square and one of the small corner squares, and is
// refined with cv::cornerSubPix.
#pragma once

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "lvicalib/config/target_config.h"
#include "lvicalib/frontend/board_detector.h"

namespace lvicalib::internal {

class AprilGridDetector {
 public:
  AprilGridDetector(const BoardTarget& target, const AprilGridOptions& options);
  ~AprilGridDetector();

  /// Corners of the tags found (ids ascending), or kNoBoard with fewer than
  /// options.min_tags tags. Thread-safe: each call borrows one of a pool of
  /// libapriltag detectors.
  BoardDetection Detect(const cv::Mat& gray) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvicalib::internal
