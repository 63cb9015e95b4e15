#include "lvicalib/calib/extrinsic_init.h"

#include "lvicalib/logging.h"

namespace lvicalib {
namespace {

template <typename Item, typename StampOf, typename RotationOf>
std::vector<RelativeRotationPair> Pairs(const std::vector<Item>& items, const PoseTrajectory& gyro,
                                        double min_gap_s, StampOf stamp, RotationOf rotation_ab) {
  std::vector<RelativeRotationPair> pairs;
  const int64_t gap = SecondsToNs(min_gap_s);
  for (size_t a = 0, b = 1; b < items.size(); ++b) {
    if (stamp(items[b]) - stamp(items[a]) < gap) continue;
    if (gyro.Covers(stamp(items[a])) && gyro.Covers(stamp(items[b]))) {
      pairs.push_back({gyro.At(stamp(items[a])).q.conjugate() * gyro.At(stamp(items[b])).q,
                       rotation_ab(items[a], items[b])});
    }
    a = b;
  }
  return pairs;
}

}  // namespace

StatusOr<HandEyeResult> CameraRotationByHandEye(const std::vector<const CameraFrame*>& frames,
                                                const PoseTrajectory& gyro, double min_gap_s) {
  auto pairs = Pairs(
      frames, gyro, min_gap_s, [](const CameraFrame* f) { return f->stamp_ns; },
      [](const CameraFrame* a, const CameraFrame* b) { return a->board.T_C_B.q * b->board.T_C_B.q.conjugate(); });
  auto r = HandEyeRotation(pairs);
  if (!r.ok()) return r.status().WithContext("camera-IMU rotation (gyro vs board poses)");
  return r;
}

StatusOr<HandEyeResult> LidarRotationByHandEye(const std::vector<ScanMatch>& matches, const PoseTrajectory& gyro,
                                               double min_gap_s) {
  auto pairs = Pairs(
      matches, gyro, min_gap_s, [](const ScanMatch& m) { return m.stamp_ns; },
      [](const ScanMatch& a, const ScanMatch& b) { return a.T_L1_Lk.q.conjugate() * b.T_L1_Lk.q; });
  auto r = HandEyeRotation(pairs);
  if (!r.ok()) return r.status().WithContext("LiDAR-IMU rotation (gyro vs LiDAR odometry)");
  return r;
}

StatusOr<HandEyeResult> InitializeLidarRotation(SensorSource& source, const std::string& topic,
                                                const TimeFieldSpec& time_field, const PoseTrajectory& gyro,
                                                const LidarOdometryOptions& options) {
  // As recorded, a fast sweep is smeared by up to a few degrees: the
  // matcher's acceptance is loosened for this first, rough pass.
  LidarOdometryOptions loose = options;
  loose.matcher.min_inlier_fraction = 0.2;
  loose.matcher.max_fitness_m2 = 0.01;
  auto raw = RunLidarOdometry(source, topic, time_field, nullptr, nullptr, loose);
  if (!raw.ok()) return raw.status();
  LOG(INFO) << "LiDAR odometry as recorded: " << raw->Describe();
  auto first = LidarRotationByHandEye(raw->matches, gyro);
  if (!first.ok()) return first.status().WithContext(source.path() + " '" + topic + "'");
  const Pose T_I_L(first->q_I_X, Vec3::Zero());
  auto deskewed = RunLidarOdometry(source, topic, time_field, &gyro, &T_I_L, options);
  if (!deskewed.ok()) return deskewed.status();
  LOG(INFO) << "LiDAR odometry deskewed by the gyro: " << deskewed->Describe();
  auto second = LidarRotationByHandEye(deskewed->matches, gyro);
  if (!second.ok()) return second.status().WithContext(source.path() + " '" + topic + "'");
  LOG(INFO) << "hand-eye R_I_L: " << first->pairs << " pairs, residual " << first->rms_deg << " deg as recorded, "
            << second->rms_deg << " deg deskewed; moved "
            << AngleBetween(first->q_I_X, second->q_I_X) * 180.0 / M_PI << " deg";
  return second;
}

}  // namespace lvicalib
