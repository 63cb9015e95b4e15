#include "lvicalib/frontend/overlay.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lvicalib/io/image_decode.h"
#include "lvicalib/output_files.h"

namespace lvicalib {

StatusOr<std::string> RenderCornerOverlayPng(const ImageMessage& msg, const CameraFrame& frame,
                          const BoardTarget& target, const std::string& path) {
  Image img;
  LVICALIB_RETURN_IF_ERROR(DecodeImage(msg, ImageColor::kGray, &img));
  cv::Mat gray(img.height, img.width, img.bytes_per_channel == 2 ? CV_16UC1 : CV_8UC1, img.data.data());
  cv::Mat bgr;
  if (img.bytes_per_channel == 2) gray.convertTo(gray, CV_8U, 1.0 / 256.0);
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  const bool ok = frame.verdict == FrameVerdict::kAccepted;
  const cv::Scalar colour = ok ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 230);
  const int r = std::max(2, img.width / 400);
  for (size_t i = 0; i < frame.corners_px.size(); ++i) {
    const cv::Point2d p(frame.corners_px[i].x(), frame.corners_px[i].y());
    cv::circle(bgr, p, r, colour, 1, cv::LINE_AA);
  }
  // Corner 0 and the board's x and y axes, when their end corners were seen.
  std::vector<int> index(static_cast<size_t>(target.NumCorners()), -1);
  for (size_t i = 0; i < frame.corners_px.size(); ++i) {
    const int id = CornerId(frame, i);
    if (id >= 0 && id < target.NumCorners()) index[static_cast<size_t>(id)] = static_cast<int>(i);
  }
  const int x_end = target.cols - 1, y_end = (target.rows - 1) * target.cols;
  if (target.NumCorners() > 0 && index[0] >= 0 && index[x_end] >= 0 && index[y_end] >= 0) {
    const auto pt = [&](int id) {
      const auto& c = frame.corners_px[static_cast<size_t>(index[id])];
      return cv::Point2d(c.x(), c.y());
    };
    cv::circle(bgr, pt(0), 3 * r, cv::Scalar(255, 0, 0), 2, cv::LINE_AA);
    cv::line(bgr, pt(0), pt(target.cols - 1), cv::Scalar(0, 0, 255), 1, cv::LINE_AA);             // x
    cv::line(bgr, pt(0), pt((target.rows - 1) * target.cols), cv::Scalar(0, 255, 0), 1, cv::LINE_AA);  // y
  }
  char text[160];
  std::snprintf(text, sizeof(text), "%lld ns  %s  rms %.3f px", static_cast<long long>(frame.stamp_ns),
                FrameVerdictName(frame.verdict).c_str(), frame.board.rms_px);
  cv::putText(bgr, text, cv::Point(10, 30), cv::FONT_HERSHEY_SIMPLEX, 0.8, colour, 2, cv::LINE_AA);
  try {
    std::vector<uchar> png;
    if (!cv::imencode(".png", bgr, png)) return Status::Error(path + ": cannot encode the overlay");
    return std::string(png.begin(), png.end());
  } catch (const cv::Exception& e) {
    return Status::Error(path + ": " + e.what());
  }
}

}  // namespace lvicalib
