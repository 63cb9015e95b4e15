// The camera front-end (DESIGN.md section 7): per frame, board corners in the
// board frame's order, the board pose T_C_B by PnP through the camchain's
// lens model, the reprojection RMS and the board plane [n_C, d_C]. Frames are
// decoded and detected in parallel while the bag streams; results are cached
// on disk per recording, so a second run does not detect again.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lvicalib/config/camchain.h"
#include "lvicalib/config/target_config.h"
#include "lvicalib/frontend/board_detector.h"
#include "lvicalib/frontend/board_pose.h"
#include "lvicalib/io/sensor_source.h"

namespace lvicalib {

enum class FrameVerdict {
  kAccepted,
  kSubsampled,      ///< skipped by every_nth / max_rate
  kDecodeFailed,
  kNoBoard,
  kOrderUnknown,
  kPoseFailed,
  kReprojection,    ///< reprojection RMS above the gate
};
std::string FrameVerdictName(FrameVerdict v);

struct CameraFrame {
  int64_t stamp_ns = 0;
  FrameVerdict verdict = FrameVerdict::kNoBoard;
  std::vector<Eigen::Vector2d> corners_px;  ///< the corners found (when detected)
  std::vector<int> corner_ids;              ///< the target's id of each, ascending
  /// False on a checkerboard with cols + rows even until ResolveBoardOrder
  /// (board_order.h) has fixed the 180-degree turn against other frames.
  bool order_resolved = true;
  BoardPose board;                          ///< T_C_B, RMS, covariance (when detected)
  Vec3 n_C = Vec3::Zero();                  ///< board plane in C, normal towards the camera
  double d_C = 0.0;                         ///< distance of the plane from the camera, m
  std::string error;                        ///< decode error, if any
};

/// The target's id of corner i of a frame (no ids: a full board, id i).
inline int CornerId(const CameraFrame& f, size_t i) {
  return f.corner_ids.empty() ? static_cast<int>(i) : f.corner_ids[i];
}

/// The frame of `frames` (sorted by stamp) nearest to t_ns and at most
/// max_dt_ns away from it, or nullptr.
const CameraFrame* NearestFrame(const std::vector<const CameraFrame*>& frames, int64_t t_ns, int64_t max_dt_ns);

struct CameraFrontendOptions {
  BoardDetectorOptions detector;
  int every_nth = 1;           ///< keep every Nth frame
  double max_rate_hz = 0.0;    ///< keep at most this many frames per second (0: all)
  double max_reproj_rms_px = 1.0;
  /// AprilGrid: a corner whose PnP reprojection error exceeds this many
  /// sigma (sigma from the frame's median corner error) is dropped and the
  /// pose solved again; 0: keep all. 5: a Gaussian corner is dropped once
  /// in 270000 (exp(-5^2 / 2) for the norm of a 2-D error).
  double corner_outlier_sigmas = 5.0;
  int threads = 0;             ///< 0: all cores
  std::string cache_dir;       ///< empty: no cache
  bool progress = true;
};

struct CameraFrontendSummary {
  int64_t frames = 0;
  int64_t counts[7] = {0, 0, 0, 0, 0, 0, 0};  ///< by FrameVerdict
  double wall_s = 0.0;
  double median_frame_ms = 0.0;  ///< decode + detect + PnP of one processed frame
  bool from_cache = false;
  std::string frame_id;  ///< header.frame_id of the topic's first image (kept in the cache too)
  int64_t Count(FrameVerdict v) const { return counts[static_cast<int>(v)]; }
  std::string Describe() const;
};

class CameraFrontend {
 public:
  /// Validates the target for calibration unless `allow_ambiguous_order`:
  /// a square checkerboard (cols == rows) is refused, as it looks the same
  /// turned by 90 degrees; one with cols + rows even is accepted, its
  /// frames' 180-degree turn left to ResolveBoardOrder (board_order.h).
  static StatusOr<CameraFrontend> Create(const CameraConfig& camera,
                                         const BoardTarget& target,
                                         const CameraFrontendOptions& options,
                                         bool allow_ambiguous_order = false);

  /// One frame: decode, detect, PnP, gate.
  CameraFrame ProcessFrame(const ImageMessage& msg) const;

  /// Every frame of `topic` in `source`, in stamp order.
  StatusOr<std::vector<CameraFrame>> ProcessRecording(SensorSource& source,
                                                      const std::string& topic,
                                                      CameraFrontendSummary* summary) const;

  const BoardTarget& target() const { return target_; }
  const CameraModel& camera() const { return camera_; }

 private:
  CameraFrontend(const CameraConfig& c, const BoardTarget& t, const CameraFrontendOptions& o);
  std::string CacheKey(const SensorSource& source, const std::string& topic) const;

  CameraConfig config_;
  BoardTarget target_;
  CameraFrontendOptions options_;
  CameraModel camera_;
  BoardDetector detector_;
};

}  // namespace lvicalib
