#include "lvicalib/calib/lidar_odometry.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <optional>

#include "lvicalib/logging.h"
#include "lvicalib/progress.h"
#include "lvicalib/residuals/lidar_imu_pose.h"

namespace lvicalib {

std::string LidarOdometry::Describe() const {
  std::string s = std::to_string(scans) + " scans, " + std::to_string(matches.size()) + " matched";
  char noise[120];
  std::snprintf(noise, sizeof(noise), " (point noise %.1f mm, median residual RMS %.1f mm)", 1e3 * point_noise_m,
                1e3 * median_residual_m);
  s += noise;
  for (const auto& [why, n] : refused) s += ", refused (" + why + "...) " + std::to_string(n);
  if (deskew_failed) s += ", outside the IMU stream " + std::to_string(deskew_failed);
  if (!match_ms.empty()) {
    std::vector<double> m = match_ms;
    std::nth_element(m.begin(), m.begin() + m.size() / 2, m.end());
    char buf[64];
    std::snprintf(buf, sizeof(buf), "; median %.1f ms to filter and match a sweep", m[m.size() / 2]);
    s += buf;
  }
  return s;
}

StatusOr<LidarOdometry> RunLidarOdometry(SensorSource& source, const std::string& topic,
                                         const TimeFieldSpec& time_field, const PoseTrajectory* gyro,
                                         const Pose* T_I_L, const LidarOdometryOptions& options,
                                         const std::function<void(const LidarScan&)>& on_deskewed) {
  const bool deskew = gyro != nullptr && T_I_L != nullptr;
  LidarOdometry out;
  // Topics() returns by value: keep the list alive while reading from it.
  const std::vector<TopicInfo> topics = source.Topics();
  const TopicInfo* info = FindTopic(topics, topic);
  const int64_t total = info ? info->message_count : 0;
  std::optional<ScanToMapMatcher> matcher;  // made at the first sweep, for its density
  std::optional<Pose> first_R;  // gyro pose at the first scan
  std::optional<Pose> last;
  std::deque<std::pair<int64_t, Vec3>> history;  // IMU origin in L1 at recent matches
  Progress progress("LiDAR odometry", total, options.progress && Progress::DefaultEnabled());
  StreamRequest req;
  req.lidar_topic = topic;
  req.lidar_time = time_field;
  req.end_ns = options.end_ns;
  StreamHandlers h;
  h.on_scan = [&](LidarScan&& scan) {
    ++out.scans;
    progress.Update(out.scans);
    std::optional<Pose> predicted;
    if (deskew) {
      // Translation over the sweep: the velocity of the IMU's origin
      // (T_L1_Lk * T_L_I) in L1 over the last matches (a 0.4 s baseline keeps
      // the match noise out of it), taken into the gyro's frame through
      // R_W_L1; the rotation's lever arm is in the gyro part.
      Vec3 v_W = Vec3::Zero();
      if (history.size() >= 2 && first_R && history.back().first > history.front().first) {
        const Vec3 v_L1 = (history.back().second - history.front().second) /
                          NsToSeconds(history.back().first - history.front().first);
        v_W = (first_R->q * T_I_L->q) * v_L1;
      }
      if (!DeskewScan(*gyro, *T_I_L, &scan, options.dt_I_L_ns, v_W).ok()) {
        ++out.deskew_failed;
        return;
      }
      const Pose R_k = gyro->At(scan.stamp_ns + options.dt_I_L_ns);
      if (!first_R) first_R = R_k;
      Pose rel = PredictedScanPose(*first_R, R_k, *T_I_L);
      if (last) rel.t = last->t;  // rotation from the gyro, position held
      if (!out.matches.empty()) predicted = rel;
    }
    int64_t pose_dt = 0;
    if (!deskew && !scan.points.empty()) {
      double sum = 0;
      for (const auto& p : scan.points) sum += p.dt_ns;
      pose_dt = static_cast<int64_t>(sum / scan.points.size());
    }
    if (on_deskewed) on_deskewed(scan);
    const auto t0 = std::chrono::steady_clock::now();
    if (!matcher) matcher.emplace(MatcherOptionsFor(scan, options.matcher));
    const ScanMatch m = matcher->Add(scan.stamp_ns, FilterScan(scan, options.filter), predicted);
    out.match_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (!m.accepted) {
      ++out.refused[m.reason.substr(0, m.reason.find_first_of("0123456789"))];
      VLOG(1) << "sweep " << m.stamp_ns << " refused: " << m.reason;
      return;
    }
    last = m.T_L1_Lk;
    if (deskew) {
      history.emplace_back(m.stamp_ns, (m.T_L1_Lk * T_I_L->Inverse()).t);
      while (history.size() > 5) history.pop_front();
    }
    out.matches.push_back(m);
    out.pose_time_offset_ns.push_back(pose_dt);
  };
  StreamReport report;
  const Status st = source.Read(req, h, &report);
  progress.Finish();
  LVICALIB_RETURN_IF_ERROR(st);
  out.time_used = report.lidar_time_used;
  if (matcher) out.point_noise_m = matcher->point_noise_m();
  if (!out.matches.empty()) {
    std::vector<double> r;
    for (const auto& m : out.matches) r.push_back(m.residual_rms_m);
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    out.median_residual_m = r[r.size() / 2];
  }
  return out;
}

}  // namespace lvicalib
