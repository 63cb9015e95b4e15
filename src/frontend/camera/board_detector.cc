#include "lvicalib/frontend/board_detector.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "aprilgrid_detector.h"
#include "lvicalib/frontend/board_pose.h"

namespace lvicalib {

std::string DetectionOutcomeName(DetectionOutcome o) {
  switch (o) {
    case DetectionOutcome::kDetected:
      return "detected";
    case DetectionOutcome::kNoBoard:
      return "no_board";
    case DetectionOutcome::kOrderUnknown:
      return "order_unknown";
    case DetectionOutcome::kPoseFailed:
      return "pose_failed";
  }
  return "?";
}

bool BoardOrderIsUnambiguous(const BoardTarget& t, std::string* why) {
  if (t.IsAprilGrid()) return true;
  if (t.cols == t.rows) {
    if (why) {
      *why = "a square grid of " + std::to_string(t.cols) + "x" + std::to_string(t.rows) +
             " inner corners looks the same turned by 90 degrees";
    }
    return false;
  }
  if ((t.cols + t.rows) % 2 == 0) {
    if (why) {
      *why = "a board of " + std::to_string(t.cols) + "x" + std::to_string(t.rows) +
             " inner corners (cols + rows even) looks the same turned by 180 degrees, so the "
             "corner order can flip between frames; use a board with cols + rows odd (e.g. " +
             std::to_string(t.cols) + "x" + std::to_string(t.rows + 1) + ")";
    }
    return false;
  }
  return true;
}

struct BoardDetector::Impl {
  BoardTarget target;
  CameraModel camera;
  BoardDetectorOptions options;
  bool unambiguous;
  std::unique_ptr<internal::AprilGridDetector> aprilgrid;  ///< for AprilGrid targets
};

BoardDetector::BoardDetector(const BoardTarget& target, const CameraModel& camera,
                             const BoardDetectorOptions& options)
    : impl_(std::make_unique<Impl>(Impl{target, camera, options, BoardOrderIsUnambiguous(target, nullptr),
                                        nullptr})) {
  if (target.IsAprilGrid()) {
    impl_->aprilgrid = std::make_unique<internal::AprilGridDetector>(target, options.aprilgrid);
  }
}
BoardDetector::~BoardDetector() = default;
BoardDetector::BoardDetector(BoardDetector&&) noexcept = default;

namespace {

/// Mean gray level in a 3x3 neighbourhood, or -1 outside the image.
double Sample(const cv::Mat& img, const Eigen::Vector2d& uv) {
  const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
  if (u < 1 || v < 1 || u >= img.cols - 1 || v >= img.rows - 1) return -1;
  double sum = 0;
  for (int dv = -1; dv <= 1; ++dv)
    for (int du = -1; du <= 1; ++du) sum += img.at<uint8_t>(v + dv, u + du);
  return sum / 9.0;
}

}  // namespace

BoardDetection BoardDetector::Detect(const Image& image) const {
  const Impl& m = *impl_;
  BoardDetection out;
  cv::Mat gray;
  if (image.bytes_per_channel == 2) {
    cv::Mat(image.height, image.width, CV_16UC(image.channels),
            const_cast<uint8_t*>(image.data.data()))
        .convertTo(gray, CV_8U, 1.0 / 256.0);
  } else {
    gray = cv::Mat(image.height, image.width, CV_8UC(image.channels),
                   const_cast<uint8_t*>(image.data.data()));
  }
  if (gray.channels() == 3) cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);
  if (m.aprilgrid) return m.aprilgrid->Detect(gray.isContinuous() ? gray : gray.clone());

  const cv::Size pattern(m.target.cols, m.target.rows);
  double scale = 1.0;
  cv::Mat small = gray;
  if (m.options.detection_max_width > 0 && gray.cols > m.options.detection_max_width) {
    scale = static_cast<double>(m.options.detection_max_width) / gray.cols;
    cv::resize(gray, small, cv::Size(), scale, scale, cv::INTER_AREA);
  }
  std::vector<cv::Point2f> corners;
  bool found = false;
  try {
    if (m.options.method == CornerMethod::kClassic) {
      // Plain thresholding first: ~2 ms on a 1000 px frame. Adaptive
      // thresholding is left out on purpose: on a partly hidden board it can
      // search for minutes (measured: 321 s on one 1600x1200 frame).
      found = cv::findChessboardCorners(small, pattern, corners, cv::CALIB_CB_FAST_CHECK);
      if (!found && scale != 1.0) {
        // A board far away in a large frame: its squares can shrink below
        // what the detector resolves on the copy (random rig 11 of the
        // study: 22 px squares at 2448 px wide, 9 px on the 1000 px copy,
        // 1 of 92 frames found there, 92 of 92 at full size, 12 ms median).
        found = cv::findChessboardCorners(gray, pattern, corners, cv::CALIB_CB_FAST_CHECK);
        if (found) scale = 1.0;
      }
      if (!found) {
        // Fallback for uneven lighting: the sector-based detector on a copy
        // of at most 640 px, whose time stays bounded (~20-100 ms).
        cv::Mat tiny = small;
        double tiny_scale = 1.0;
        if (small.cols > 640) {
          tiny_scale = 640.0 / small.cols;
          cv::resize(small, tiny, cv::Size(), tiny_scale, tiny_scale, cv::INTER_AREA);
        }
        found = cv::findChessboardCornersSB(tiny, pattern, corners, cv::CALIB_CB_NORMALIZE_IMAGE);
        if (found && tiny_scale != 1.0) {
          for (auto& c : corners) c *= static_cast<float>(1.0 / tiny_scale);
        }
      }
    } else {
      found = cv::findChessboardCornersSB(small, pattern, corners,
                                          cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY);
    }
  } catch (const cv::Exception&) {
    found = false;
  }
  if (!found || corners.size() != static_cast<size_t>(m.target.NumCorners())) {
    out.outcome = DetectionOutcome::kNoBoard;
    return out;
  }
  if (scale != 1.0) {
    for (auto& c : corners) c *= static_cast<float>(1.0 / scale);
  }
  // Sub-pixel refinement at full resolution, with a window well inside a
  // square (classic corners always; SB ones when they came from a downscale).
  if (m.options.method == CornerMethod::kClassic || scale != 1.0) {
    double spacing = 1e9;
    for (int r = 0; r < m.target.rows; ++r)
      for (int c = 0; c + 1 < m.target.cols; ++c) {
        const auto d = corners[r * m.target.cols + c + 1] - corners[r * m.target.cols + c];
        spacing = std::min(spacing, static_cast<double>(std::hypot(d.x, d.y)));
      }
    const int half = std::clamp(static_cast<int>(0.35 * spacing), 2, 15);
    cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  }

  const int cols = m.target.cols, rows = m.target.rows;
  auto at = [&](int r, int c) { return Eigen::Vector2d(corners[r * cols + c].x, corners[r * cols + c].y); };
  // (1) Handedness: x (along a row) then y (down the columns) must turn
  // clockwise in the image, for z_B to point away from the camera.
  const Eigen::Vector2d ex = at(0, cols - 1) - at(0, 0), ey = at(rows - 1, 0) - at(0, 0);
  if (ex.x() * ey.y() - ex.y() * ey.x() < 0) {
    for (int r = 0; r < rows; ++r) {
      std::reverse(corners.begin() + r * cols, corners.begin() + (r + 1) * cols);
    }
  }
  out.corners_px.resize(corners.size());
  for (size_t i = 0; i < corners.size(); ++i) out.corners_px[i] = Eigen::Vector2d(corners[i].x, corners[i].y);
  out.corner_ids.resize(corners.size());
  for (size_t i = 0; i < corners.size(); ++i) out.corner_ids[i] = static_cast<int>(i);

  // (2) 180 degrees: compare the square at (-s/2, -s/2), black by convention,
  // with its white neighbour at (+s/2, -s/2).
  std::vector<Vec3> X(corners.size());
  for (int i = 0; i < m.target.NumCorners(); ++i) X[i] = m.target.CornerInBoard(i);
  auto pose = SolveBoardPose(m.camera, X, out.corners_px);
  if (!pose.ok()) {
    out.outcome = DetectionOutcome::kPoseFailed;
    return out;
  }
  if (!m.unambiguous) {
    out.outcome = DetectionOutcome::kDetected;
    out.order_resolved = false;
    return out;
  }
  const double sx = m.target.col_spacing_m, sy = m.target.row_spacing_m;
  auto level = [&](const Pose& T, double x, double y) {
    Eigen::Vector2d uv;
    if (!m.camera.Project(T * Vec3(x, y, 0), &uv)) return -1.0;
    return Sample(gray, uv);
  };
  double dark = level(pose->T_C_B, -0.5 * sx, -0.5 * sy), light = level(pose->T_C_B, 0.5 * sx, -0.5 * sy);
  if (dark < 0 || light < 0) {
    // Corner 0's outer squares are outside the image: use the opposite end of
    // the first row, whose outer square is black iff cols is even.
    const double xe = (cols - 0.5) * sx;
    dark = level(pose->T_C_B, xe, -0.5 * sy);
    light = level(pose->T_C_B, xe - sx, -0.5 * sy);
    if (cols % 2 == 1) std::swap(dark, light);
  }
  if (dark < 0 || light < 0 || std::abs(dark - light) < 10) {
    out.outcome = DetectionOutcome::kOrderUnknown;
    return out;
  }
  if (dark > light) {
    std::reverse(out.corners_px.begin(), out.corners_px.end());  // turn by 180 degrees
  }
  out.order_resolved = true;
  out.outcome = DetectionOutcome::kDetected;
  return out;
}

}  // namespace lvicalib
