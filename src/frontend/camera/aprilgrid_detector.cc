#include "aprilgrid_detector.h"
#include "aprilgrid_family.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

#include <opencv2/imgproc.hpp>

#include "lvicalib/logging.h"

namespace lvicalib::internal {
namespace {

/// One libapriltag detector with its own family copy (the library keeps its
/// decode table in the family, so two detectors must not share one).
struct Slot {
  WideBorderFamily family;
  apriltag_detector_t* td = nullptr;
  explicit Slot(const AprilGridOptions& o) {
    td = apriltag_detector_create();
    apriltag_detector_add_family_bits(td, &family.family, o.max_bits_corrected);
    td->nthreads = 1;  // frames are detected in parallel, one per thread
    td->quad_sigma = 0.0f;
    td->refine_edges = true;
    td->decode_sharpening = 0.25;
  }
  ~Slot() {
    apriltag_detector_destroy(td);  // frees the family's decode table too
  }
};

}  // namespace

struct AprilGridDetector::Impl {
  BoardTarget target;
  AprilGridOptions options;
  cv::Mat tone_lut;  ///< 255 (v / 255)^tone_gamma, built once; empty for gamma 1
  mutable std::mutex mu;
  mutable std::vector<std::unique_ptr<Slot>> free_slots;

  std::unique_ptr<Slot> Acquire() const {
    std::lock_guard<std::mutex> lock(mu);
    if (free_slots.empty()) return std::make_unique<Slot>(options);
    auto s = std::move(free_slots.back());
    free_slots.pop_back();
    return s;
  }
  void Release(std::unique_ptr<Slot> s) const {
    std::lock_guard<std::mutex> lock(mu);
    free_slots.push_back(std::move(s));
  }
};

AprilGridDetector::AprilGridDetector(const BoardTarget& target, const AprilGridOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->target = target;
  impl_->options = options;
  if (options.tone_gamma != 1.0) {
    impl_->tone_lut = cv::Mat(1, 256, CV_8U);
    for (int i = 0; i < 256; ++i) {
      impl_->tone_lut.at<uint8_t>(i) = cv::saturate_cast<uint8_t>(255.0 * std::pow(i / 255.0, options.tone_gamma));
    }
  }
}
AprilGridDetector::~AprilGridDetector() = default;

namespace {

struct TagSeen {
  int tag = 0;  ///< 0-based, code offset removed
  std::array<cv::Point2f, 4> p;
  double side_px = 0;
};

/// One libapriltag pass at decimation `decimate`; only tags of the grid, and
/// none whose id was seen twice (a foreign tag of the same code).
std::vector<TagSeen> RunPass(Slot& slot, const cv::Mat& gray, float decimate, const BoardTarget& t) {
  slot.td->quad_decimate = decimate;
  image_u8_t im{gray.cols, gray.rows, static_cast<int32_t>(gray.step), const_cast<uint8_t*>(gray.ptr<uint8_t>(0))};
  zarray_t* dets = apriltag_detector_detect(slot.td, &im);
  std::map<int, TagSeen> seen;
  std::vector<int> twice;
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(dets, i, &d);
    const int k = d->id - t.code_offset;
    if (k < 0 || k >= t.NumTags()) continue;
    TagSeen s;
    s.tag = k;
    for (int j = 0; j < 4; ++j) s.p[j] = cv::Point2f(static_cast<float>(d->p[j][0]), static_cast<float>(d->p[j][1]));
    for (int j = 0; j < 4; ++j) {
      const cv::Point2f e = s.p[(j + 1) % 4] - s.p[j];
      s.side_px += 0.25 * std::hypot(e.x, e.y);
    }
    if (!seen.emplace(k, s).second) twice.push_back(k);
  }
  apriltag_detections_destroy(dets);
  for (int k : twice) seen.erase(k);
  std::vector<TagSeen> out;
  for (auto& [k, s] : seen) out.push_back(s);
  return out;
}

}  // namespace

BoardDetection AprilGridDetector::Detect(const cv::Mat& gray) const {
  const Impl& m = *impl_;
  const BoardTarget& t = m.target;
  const AprilGridOptions& o = m.options;
  BoardDetection out;
  out.outcome = DetectionOutcome::kNoBoard;
  out.order_resolved = true;  // the codes fix it
  // A concave tone curve before the quad search: where a tag's corner meets
  // a corner square, the X-junction's pixels sit at the local mid-level,
  // which is libapriltag's threshold, so the tag's white ring is cut there
  // at random and the tag is lost (1 in 3 tags at full resolution,
  // measured). Through a concave curve the mid-level lands above the
  // threshold (the mean of the transformed extremes), so the junctions turn
  // white and the rings stay whole; the edges move by a fraction of a
  // pixel, which cornerSubPix on the original image takes out.
  cv::Mat toned;  // its own pixels: cornerSubPix below refines on `gray` as it came
  if (m.tone_lut.empty()) {
    toned = gray;
  } else {
    cv::LUT(gray, m.tone_lut, toned);
  }
  std::unique_ptr<Slot> slot = m.Acquire();
  std::vector<TagSeen> tags;
  // Coarse first, finer while the grid is not complete and the tags found
  // are small for the decimation (or too few were found to judge). A pass
  // that finds no tag of the grid ends the search: a frame without the
  // board would otherwise run every pass (~100 ms at 1600x1200, against
  // 14 ms), and a grid whose tags are all too small for the first pass
  // (under 15 px at 1.5) would give corners too coarse to use.
  for (float dec = std::max(1.0f, o.quad_decimate); ; dec = std::max(1.0f, dec / 2)) {
    std::vector<TagSeen> pass = RunPass(*slot, toned, dec, t);
    for (const TagSeen& s : pass) {
      const auto it = std::find_if(tags.begin(), tags.end(), [&](const TagSeen& a) { return a.tag == s.tag; });
      if (it == tags.end()) tags.push_back(s);
    }
    if (dec <= 1.0f || tags.empty() || static_cast<int>(tags.size()) == t.NumTags()) break;
    std::vector<double> sides;
    for (const TagSeen& s : tags) sides.push_back(s.side_px);
    double median = 0;
    if (!sides.empty()) {
      std::nth_element(sides.begin(), sides.begin() + sides.size() / 2, sides.end());
      median = sides[sides.size() / 2];
    }
    if (static_cast<int>(tags.size()) >= o.min_tags && median >= o.min_tag_side_px_per_decimation * dec) break;
  }
  m.Release(std::move(slot));
  if (static_cast<int>(tags.size()) < o.min_tags) return out;
  std::sort(tags.begin(), tags.end(), [](const TagSeen& a, const TagSeen& b) { return a.tag < b.tag; });

  // Sub-pixel refinement, per tag with a window inside both the tag's two-bit
  // border (0.2 of its side) and the corner square (tagSpacing of its side),
  // so no other edge falls in it.
  std::vector<std::pair<int, cv::Point2f>> corners;
  for (const TagSeen& s : tags) {
    const double room = s.side_px * std::min(0.2, t.tag_spacing);
    const int half = std::clamp(static_cast<int>(o.subpix_window_fraction * room), 1, o.max_subpix_half_window_px);
    std::vector<cv::Point2f> pts(s.p.begin(), s.p.end());
    const std::vector<cv::Point2f> before = pts;
    bool inside = true;
    for (const auto& p : pts) {
      inside = inside && p.x >= half + 1 && p.y >= half + 1 && p.x < gray.cols - half - 1 && p.y < gray.rows - half - 1;
    }
    if (!inside) continue;  // a corner at the image's edge: its window is cut
    cv::cornerSubPix(gray, pts, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
    // A corner that moves further than libapriltag's corners err has locked
    // onto another junction: the whole tag is dropped.
    bool ok = true;
    for (int j = 0; j < 4; ++j) {
      const cv::Point2f d = pts[j] - before[j];
      ok = ok && std::hypot(d.x, d.y) <= o.max_subpix_shift_px;
    }
    if (!ok) continue;
    const auto ids = t.TagCorners(s.tag);
    for (int j = 0; j < 4; ++j) corners.emplace_back(ids[j], pts[j]);
  }
  if (static_cast<int>(corners.size()) < 4 * o.min_tags) return out;
  std::sort(corners.begin(), corners.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [id, p] : corners) {
    out.corner_ids.push_back(id);
    out.corners_px.emplace_back(p.x, p.y);
  }
  out.tags = static_cast<int>(corners.size() / 4);
  out.outcome = DetectionOutcome::kDetected;
  return out;
}

}  // namespace lvicalib::internal
