#include "lvicalib/frontend/camera_frontend.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "lvicalib/io/image_decode.h"
#include "lvicalib/logging.h"
#include "lvicalib/output_files.h"
#include "lvicalib/progress.h"
#include "lvicalib/threads.h"

namespace lvicalib {
namespace {

// 2: corners and covariance written exactly; 3: the frame id; 4: corner ids;
// 5: the classic detector retries a downscaled frame at full size
constexpr int kCacheVersion = 5;

uint64_t Fnv(const std::string& s, uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

/// A bounded queue between the bag reader and the workers.
template <typename T>
class BoundedQueue {
 public:
  explicit BoundedQueue(size_t capacity) : capacity_(capacity) {}
  void Push(T item) {
    std::unique_lock<std::mutex> lock(mu_);
    not_full_.wait(lock, [&] { return items_.size() < capacity_; });
    items_.push_back(std::move(item));
    not_empty_.notify_one();
  }
  bool Pop(T* item) {
    std::unique_lock<std::mutex> lock(mu_);
    not_empty_.wait(lock, [&] { return !items_.empty() || closed_; });
    if (items_.empty()) return false;
    *item = std::move(items_.front());
    items_.pop_front();
    not_full_.notify_one();
    return true;
  }
  void Close() {
    std::lock_guard<std::mutex> lock(mu_);
    closed_ = true;
    not_empty_.notify_all();
  }

 private:
  size_t capacity_;
  std::deque<T> items_;
  bool closed_ = false;
  std::mutex mu_;
  std::condition_variable not_full_, not_empty_;
};

bool WriteCache(const std::string& path, const std::vector<CameraFrame>& frames, const std::string& frame_id) {
  auto out = OutputFile::Create(path);
  if (!out.ok()) return false;
  FILE* f = (*out)->stream();
  std::fprintf(f, "lvicalib-camera-cache %d %zu\n", kCacheVersion, frames.size());
  // The rest of the line is the frame id (one with a line break is not kept).
  const bool one_line = frame_id.find_first_of("\r\n") == std::string::npos;
  std::fprintf(f, "frame_id %s\n", one_line ? frame_id.c_str() : "");
  for (const auto& fr : frames) {
    const Pose& T = fr.board.T_C_B;
    std::fprintf(f, "%lld %d %d %.17g %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %zu",
                 static_cast<long long>(fr.stamp_ns), static_cast<int>(fr.verdict), fr.order_resolved ? 1 : 0,
                 fr.board.rms_px, fr.board.iterations, T.q.x(), T.q.y(), T.q.z(), T.q.w(), T.t.x(), T.t.y(), T.t.z(),
                 fr.corners_px.size());
    for (int id : fr.corner_ids) std::fprintf(f, " %d", id);
    // %.17g: every double reads back bit for bit, so a run from the cache
    // is the run that detected (9 digits moved the corners by 1e-6 px and
    // the smoothed T_I_L by 1e-7 between the first run and the next).
    for (const auto& c : fr.corners_px) std::fprintf(f, " %.17g %.17g", c.x(), c.y());
    for (int i = 0; i < 36; ++i) std::fprintf(f, " %.17g", fr.board.covariance.data()[i]);
    std::fprintf(f, "\n");
  }
  return (*out)->Commit().ok();
}

// The cache is input too: any inconsistency (a verdict out of range, a
// corner count that is not the board's, more frames than the recording has,
// a non-finite value, a truncated line) drops it, with the reason in *why,
// and the images are detected again.
bool ReadCache(const std::string& path, int board_corners, int64_t max_frames, std::vector<CameraFrame>* frames,
               std::string* frame_id, std::string* why) {
  std::ifstream in(path);
  if (!in) return false;  // no cache yet: not an inconsistency
  std::string magic;
  int version = 0;
  long long n = 0;
  if (!(in >> magic >> version >> n) || magic != "lvicalib-camera-cache" || version != kCacheVersion) {
    *why = "not a cache of this version";
    return false;
  }
  if (n < 0 || (max_frames > 0 && n > max_frames)) {
    *why = "it lists " + std::to_string(n) + " frames, the recording has " + std::to_string(max_frames);
    return false;
  }
  std::string line;
  std::getline(in, line);  // the end of the first line
  if (!std::getline(in, line) || line.rfind("frame_id", 0) != 0) {
    *why = "the frame_id line is missing";
    return false;
  }
  *frame_id = line.size() > 9 ? line.substr(9) : std::string();
  frames->clear();
  for (long long i = 0; i < n; ++i) {
    CameraFrame fr;
    long long stamp;
    int verdict, resolved;
    double q[4], t[3];
    long long nc;
    if (!(in >> stamp >> verdict >> resolved >> fr.board.rms_px >> fr.board.iterations >> q[0] >> q[1] >> q[2] >>
          q[3] >> t[0] >> t[1] >> t[2] >> nc)) {
      *why = "frame " + std::to_string(i) + " is truncated or not numeric";
      return false;
    }
    if (verdict < 0 || verdict > static_cast<int>(FrameVerdict::kReprojection)) {
      *why = "frame " + std::to_string(i) + " has verdict " + std::to_string(verdict) + ", out of range";
      return false;
    }
    if (nc < 0 || nc > board_corners) {
      *why = "frame " + std::to_string(i) + " has " + std::to_string(nc) + " corners, the board " +
             std::to_string(board_corners);
      return false;
    }
    fr.stamp_ns = stamp;
    fr.verdict = static_cast<FrameVerdict>(verdict);
    fr.order_resolved = resolved != 0;
    fr.corner_ids.resize(static_cast<size_t>(nc));
    for (size_t k = 0; k < fr.corner_ids.size(); ++k) {
      in >> fr.corner_ids[k];
      if (!in || fr.corner_ids[k] < 0 || fr.corner_ids[k] >= board_corners ||
          (k > 0 && fr.corner_ids[k] <= fr.corner_ids[k - 1])) {
        *why = "frame " + std::to_string(i) + " has corner ids that are not the board's, ascending";
        return false;
      }
    }
    fr.corners_px.resize(static_cast<size_t>(nc));
    for (auto& c : fr.corners_px) in >> c.x() >> c.y();
    for (int k = 0; k < 36; ++k) in >> fr.board.covariance.data()[k];
    const Eigen::Vector4d qv(q[0], q[1], q[2], q[3]);
    bool finite = in && qv.allFinite() && qv.norm() > 0.5 && Vec3(t[0], t[1], t[2]).allFinite() &&
                  std::isfinite(fr.board.rms_px) && fr.board.covariance.allFinite();
    for (const auto& c : fr.corners_px) finite = finite && c.allFinite();
    if (!finite) {
      *why = "frame " + std::to_string(i) + " is truncated or has a non-finite value";
      return false;
    }
    // As written: normalising a unit quaternion again can move its last
    // bit; only a hand-edited cache is normalised.
    fr.board.T_C_B.q = Quat(q[3], q[0], q[1], q[2]);
    if (std::abs(qv.norm() - 1.0) > 1e-12) fr.board.T_C_B.q.normalize();
    fr.board.T_C_B.t = Vec3(t[0], t[1], t[2]);
    if (fr.verdict == FrameVerdict::kAccepted || fr.verdict == FrameVerdict::kReprojection) {
      BoardPlaneInCamera(fr.board.T_C_B, &fr.n_C, &fr.d_C);
    }
    frames->push_back(std::move(fr));
  }
  return true;
}

}  // namespace

const CameraFrame* NearestFrame(const std::vector<const CameraFrame*>& frames, int64_t t_ns, int64_t max_dt_ns) {
  auto it = std::lower_bound(frames.begin(), frames.end(), t_ns,
                             [](const CameraFrame* f, int64_t t) { return f->stamp_ns < t; });
  const CameraFrame* best = nullptr;
  if (it != frames.end()) best = *it;
  if (it != frames.begin() && (best == nullptr || t_ns - (*(it - 1))->stamp_ns < best->stamp_ns - t_ns)) {
    best = *(it - 1);
  }
  if (best == nullptr || std::llabs(best->stamp_ns - t_ns) > max_dt_ns) return nullptr;
  return best;
}

std::string FrameVerdictName(FrameVerdict v) {
  switch (v) {
    case FrameVerdict::kAccepted:
      return "accepted";
    case FrameVerdict::kSubsampled:
      return "subsampled";
    case FrameVerdict::kDecodeFailed:
      return "decode_failed";
    case FrameVerdict::kNoBoard:
      return "no_board";
    case FrameVerdict::kOrderUnknown:
      return "order_unknown";
    case FrameVerdict::kPoseFailed:
      return "pose_failed";
    case FrameVerdict::kReprojection:
      return "reprojection_gate";
  }
  return "?";
}

std::string CameraFrontendSummary::Describe() const {
  std::ostringstream os;
  os << frames << " frames";
  for (int v = 0; v < 7; ++v) {
    if (counts[v] > 0) os << ", " << FrameVerdictName(static_cast<FrameVerdict>(v)) << " " << counts[v];
  }
  char buf[128];
  std::snprintf(buf, sizeof(buf), "; %.1f s wall, median %.1f ms per processed frame%s", wall_s,
                median_frame_ms, from_cache ? " (from cache)" : "");
  return os.str() + buf;
}

CameraFrontend::CameraFrontend(const CameraConfig& c, const BoardTarget& t,
                               const CameraFrontendOptions& o)
    : config_(c), target_(t), options_(o), camera_(c.intrinsics), detector_(t, camera_, o.detector) {}

StatusOr<CameraFrontend> CameraFrontend::Create(const CameraConfig& camera,
                                                const BoardTarget& target,
                                                const CameraFrontendOptions& options,
                                                bool allow_ambiguous_order) {
  std::string why;
  if (!allow_ambiguous_order && !target.IsAprilGrid() && target.cols == target.rows &&
      !BoardOrderIsUnambiguous(target, &why)) {
    return Status::Error(target.path + ": " + why +
                         ". The camera-IMU residuals need the same corner order in every frame.");
  }
  if (options.every_nth < 1) return Status::Error("every_nth should be >= 1");
  if (options.max_rate_hz < 0) return Status::Error("max_rate_hz should be >= 0");
  return CameraFrontend(camera, target, options);
}

CameraFrame CameraFrontend::ProcessFrame(const ImageMessage& msg) const {
  CameraFrame out;
  out.stamp_ns = msg.stamp_ns;
  Image gray;
  // Compressed payloads of another size are refused from their header,
  // before decoding.
  const Status st = DecodeImage(msg, ImageColor::kGray, &gray, config_.intrinsics.width,
                                config_.intrinsics.height);
  if (!st.ok()) {
    out.verdict = FrameVerdict::kDecodeFailed;
    out.error = st.message();
    return out;
  }
  // Frames of another size than the camchain's resolution cannot be used
  // with its intrinsics (the outside probe: 400x300 frames against an
  // 800x600 camchain gave T_I_C 166 degrees off with exit 0).
  const PinholeIntrinsics& K = config_.intrinsics;
  if (K.width > 0 && K.height > 0 && (gray.width != K.width || gray.height != K.height)) {
    out.verdict = FrameVerdict::kDecodeFailed;
    out.error = "the image is " + std::to_string(gray.width) + "x" + std::to_string(gray.height) +
                ", the camchain's resolution " + std::to_string(K.width) + "x" + std::to_string(K.height);
    return out;
  }
  const BoardDetection det = detector_.Detect(gray);
  switch (det.outcome) {
    case DetectionOutcome::kNoBoard:
      out.verdict = FrameVerdict::kNoBoard;
      return out;
    case DetectionOutcome::kOrderUnknown:
      out.verdict = FrameVerdict::kOrderUnknown;
      return out;
    case DetectionOutcome::kPoseFailed:
      out.verdict = FrameVerdict::kPoseFailed;
      return out;
    case DetectionOutcome::kDetected:
      break;
  }
  std::vector<Vec3> X(det.corners_px.size());
  for (size_t i = 0; i < X.size(); ++i) X[i] = target_.CornerInBoard(det.corner_ids[i]);
  auto pose = SolveBoardPose(camera_, X, det.corners_px);
  if (!pose.ok()) {
    out.verdict = FrameVerdict::kPoseFailed;
    out.error = pose.status().message();
    return out;
  }
  out.corners_px = det.corners_px;
  out.corner_ids = det.corner_ids;
  out.order_resolved = det.order_resolved;
  if (target_.IsAprilGrid() && options_.corner_outlier_sigmas > 0) {
    // A partial target can lose a corner without losing the frame: a corner
    // whose refinement locked onto another junction (seen: 4.6 px off,
    // among 0.05 px RMS) is dropped against the spread of the others,
    // sigma from their median error (the median of a 2-D Gaussian's norm is
    // 1.177 sigma), and the pose solved again.
    std::vector<double> err(X.size());
    for (size_t i = 0; i < X.size(); ++i) {
      Eigen::Vector2d uv;
      err[i] = camera_.Project(pose->T_C_B * X[i], &uv) ? (uv - out.corners_px[i]).norm() : 1e30;
    }
    std::vector<double> sorted = err;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double sigma = sorted[sorted.size() / 2] / 1.177;
    // sigma 0 (an exact fit) leaves nothing to judge by.
    const double gate = sigma > 0 ? options_.corner_outlier_sigmas * sigma : 1e30;
    std::vector<Vec3> X_kept;
    std::vector<Eigen::Vector2d> z_kept;
    std::vector<int> id_kept;
    for (size_t i = 0; i < X.size(); ++i) {
      if (err[i] > gate) continue;
      X_kept.push_back(X[i]);
      z_kept.push_back(out.corners_px[i]);
      id_kept.push_back(out.corner_ids[i]);
    }
    if (X_kept.size() < X.size()) {
      if (static_cast<int>(X_kept.size()) < 4 * options_.detector.aprilgrid.min_tags) {
        out.verdict = FrameVerdict::kNoBoard;
        return out;
      }
      auto again = SolveBoardPose(camera_, X_kept, z_kept);
      if (!again.ok()) {
        out.verdict = FrameVerdict::kPoseFailed;
        out.error = again.status().message();
        return out;
      }
      pose = std::move(again);
      out.corners_px = std::move(z_kept);
      out.corner_ids = std::move(id_kept);
    }
  }
  out.board = *pose;
  BoardPlaneInCamera(pose->T_C_B, &out.n_C, &out.d_C);
  out.verdict = pose->rms_px <= options_.max_reproj_rms_px ? FrameVerdict::kAccepted
                                                           : FrameVerdict::kReprojection;
  return out;
}

std::string CameraFrontend::CacheKey(const SensorSource& source, const std::string& topic) const {
  struct stat st;
  std::ostringstream os;
  char real[4096];
  const char* abs = realpath(source.path().c_str(), real);
  os << (abs ? abs : source.path().c_str());
  if (stat(source.path().c_str(), &st) == 0) os << "|" << st.st_size << "|" << st.st_mtime;
  if (S_ISDIR(st.st_mode)) {
    // A folder recording (a rosbag2 folder, the folder format): a file
    // rewritten in place changes the folder's own size and time in no way,
    // so every file in it counts (its bytes and its latest change).
    std::error_code ec;
    uintmax_t bytes = 0;
    int64_t latest = 0;
    for (auto it = std::filesystem::recursive_directory_iterator(source.path(), ec);
         !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
      struct stat f;
      if (it->is_regular_file(ec) && stat(it->path().c_str(), &f) == 0) {
        bytes += f.st_size;
        latest = std::max<int64_t>(latest, int64_t{f.st_mtim.tv_sec} * 1000000000 + f.st_mtim.tv_nsec);
      }
    }
    os << "|" << bytes << "|" << latest;
  }
  const PinholeIntrinsics& k = config_.intrinsics;
  char buf[512];
  std::snprintf(buf, sizeof(buf), "|%s|%.17g,%.17g,%.17g,%.17g,%d,%.17g,%.17g,%.17g,%.17g,%.17g|%d,%d,%.17g,%.17g",
                topic.c_str(), k.fu, k.fv, k.cu, k.cv, static_cast<int>(k.distortion), k.coeffs[0],
                k.coeffs[1], k.coeffs[2], k.coeffs[3], k.radtan_k3, target_.cols, target_.rows,
                target_.col_spacing_m, target_.row_spacing_m);
  const AprilGridOptions& a = options_.detector.aprilgrid;
  os << buf << "|" << target_.Describe() << "|" << a.min_tags << "," << a.quad_decimate << ","
     << a.min_tag_side_px_per_decimation << "," << a.tone_gamma << "," << a.max_bits_corrected << ","
     << a.subpix_window_fraction << "," << a.max_subpix_half_window_px << "," << a.max_subpix_shift_px << ","
     << options_.corner_outlier_sigmas;
  os << "|" << static_cast<int>(options_.detector.method) << ","
     << options_.detector.detection_max_width << "," << options_.every_nth << ","
     << options_.max_rate_hz << "," << options_.max_reproj_rms_px << "|v" << kCacheVersion;
  char hex[32];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(Fnv(os.str())));
  return hex;
}

StatusOr<std::vector<CameraFrame>> CameraFrontend::ProcessRecording(
    SensorSource& source, const std::string& topic, CameraFrontendSummary* summary) const {
  const auto start = std::chrono::steady_clock::now();
  CameraFrontendSummary local;
  if (summary == nullptr) summary = &local;
  *summary = CameraFrontendSummary{};

  int64_t total = 0;  // the topic's messages, from the recording's index
  for (const auto& t : source.Topics()) {
    if (t.name == topic) total = t.message_count;
  }
  std::string cache_path;
  bool use_cache = !options_.cache_dir.empty();
  if (use_cache) {
    std::error_code ec;
    std::filesystem::create_directories(options_.cache_dir, ec);
    if (ec) {
      LOG(WARNING) << options_.cache_dir << ": the detection cache folder cannot be made (" << ec.message()
                   << "); detections are not cached";
      use_cache = false;
    }
  }
  if (use_cache) {
    cache_path = options_.cache_dir + "/camera_" + CacheKey(source, topic) + ".txt";
    std::vector<CameraFrame> cached;
    std::string why;
    if (ReadCache(cache_path, target_.NumCorners(), total, &cached, &summary->frame_id, &why)) {
      summary->from_cache = true;
      summary->frames = static_cast<int64_t>(cached.size());
      for (const auto& f : cached) ++summary->counts[static_cast<int>(f.verdict)];
      summary->wall_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      LOG(INFO) << "camera front-end: " << cached.size() << " frames from the cache " << cache_path;
      return cached;
    }
    if (!why.empty()) {
      LOG(WARNING) << cache_path << ": the detection cache is dropped (" << why << "); detecting again";
    }
  }

  Progress progress("detecting the board", total, options_.progress && Progress::DefaultEnabled());

  struct Job {
    size_t index;
    ImageMessage msg;
  };
  std::vector<CameraFrame> frames;
  std::vector<double> times_ms;
  std::mutex mu;
  BoundedQueue<Job> queue(8);
  const int threads = WorkerThreads(options_.threads);
  std::vector<std::thread> workers;
  int64_t done = 0;
  for (int t = 0; t < threads; ++t) {
    workers.emplace_back([&]() {
      Job job;
      while (queue.Pop(&job)) {
        const auto t0 = std::chrono::steady_clock::now();
        // An exception from OpenCV (or anything under it) is this frame's
        // failure, never the process's.
        CameraFrame f;
        try {
          f = ProcessFrame(job.msg);
        } catch (const std::exception& e) {
          f = CameraFrame{};
          f.stamp_ns = job.msg.stamp_ns;
          f.verdict = FrameVerdict::kDecodeFailed;
          f.error = std::string("processing failed: ") + e.what();
        }
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        std::lock_guard<std::mutex> lock(mu);
        frames[job.index] = std::move(f);
        times_ms.push_back(ms);
        progress.Update(++done);
      }
    });
  }
  StreamRequest req;
  req.camera_topics = {topic};
  int64_t seen = 0;
  int64_t last_kept_ns = INT64_MIN;
  const int64_t min_gap_ns =
      options_.max_rate_hz > 0 ? static_cast<int64_t>(0.999e9 / options_.max_rate_hz) : 0;
  StreamHandlers handlers;
  handlers.on_image = [&](ImageMessage&& msg) {
    const bool keep = (seen++ % options_.every_nth == 0) &&
                      (last_kept_ns == INT64_MIN || msg.stamp_ns - last_kept_ns >= min_gap_ns);
    size_t index;
    {
      std::lock_guard<std::mutex> lock(mu);
      index = frames.size();
      frames.emplace_back();
      frames.back().stamp_ns = msg.stamp_ns;
      frames.back().verdict = FrameVerdict::kSubsampled;
      if (!keep) {
        progress.Update(++done);
        return;
      }
    }
    last_kept_ns = msg.stamp_ns;
    queue.Push(Job{index, std::move(msg)});
  };
  StreamReport report;
  const Status st = source.Read(req, handlers, &report);
  queue.Close();
  for (auto& w : workers) w.join();
  progress.Finish();
  LVICALIB_RETURN_IF_ERROR(st);
  if (const TopicReadStats* s = report.Find(topic)) {
    summary->frames = s->messages;
    summary->frame_id = s->frame_id;
    summary->counts[static_cast<int>(FrameVerdict::kDecodeFailed)] += s->decode_failures;
  }
  int shown = 0;
  for (const auto& f : frames) {
    ++summary->counts[static_cast<int>(f.verdict)];
    if (f.verdict == FrameVerdict::kDecodeFailed && !f.error.empty() && shown++ < 3) {
      LOG(WARNING) << "'" << topic << "' frame at " << f.stamp_ns << " ns not used: " << f.error;
    }
  }
  // Every frame undecodable or of the wrong size: the topic is unusable,
  // and an empty detection list would fail later for a wrong reason.
  int64_t processed = 0, failed = 0;
  const std::string* first_error = nullptr;
  for (const auto& f : frames) {
    if (f.verdict == FrameVerdict::kSubsampled) continue;
    ++processed;
    if (f.verdict == FrameVerdict::kDecodeFailed) {
      ++failed;
      if (first_error == nullptr && !f.error.empty()) first_error = &f.error;
    }
  }
  if (processed > 0 && failed == processed) {
    return Status::Error(source.path() + ": camera topic '" + topic + "': none of its " +
                         std::to_string(processed) + " frames could be used; the first: " +
                         (first_error ? *first_error : std::string("(no reason recorded)")));
  }
  if (!times_ms.empty()) {
    std::nth_element(times_ms.begin(), times_ms.begin() + times_ms.size() / 2, times_ms.end());
    summary->median_frame_ms = times_ms[times_ms.size() / 2];
  }
  summary->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!cache_path.empty() && !WriteCache(cache_path, frames, summary->frame_id)) {
    LOG(WARNING) << cache_path << ": could not write the detection cache";
  }
  return frames;
}

}  // namespace lvicalib
