#include "lvicalib/calib/extrinsic_init.h"

#include "lvicalib/logging.h"
#include "lvicalib/units.h"

namespace lvicalib {
namespace {

template <typename Item, typename StampOf, typename RotationOf>
std::vector<RelativeRotationPair> Pairs(const std::vector<Item>& items, const PoseTrajectory& gyro,
                                        double dt_I_S_s, double min_gap_s, StampOf stamp, RotationOf rotation_ab) {
  std::vector<RelativeRotationPair> pairs;
  const int64_t gap = SecondsToNs(min_gap_s), dt = SecondsToNs(dt_I_S_s);
  for (size_t a = 0, b = 1; b < items.size(); ++b) {
    if (stamp(items[b]) - stamp(items[a]) < gap) continue;
    const int64_t t_a = stamp(items[a]) + dt, t_b = stamp(items[b]) + dt;
    if (gyro.Covers(t_a) && gyro.Covers(t_b)) {
      pairs.push_back({gyro.At(t_a).q.conjugate() * gyro.At(t_b).q, rotation_ab(items[a], items[b])});
    }
    a = b;
  }
  return pairs;
}

template <typename Item, typename StampOf, typename RotationOf>
std::vector<RotationInterval> Intervals(const std::vector<Item>& items, double max_gap_s, StampOf stamp,
                                        RotationOf rotation_ab) {
  std::vector<RotationInterval> out;
  const int64_t gap = SecondsToNs(max_gap_s);
  for (size_t b = 1; b < items.size(); ++b) {
    const int64_t t_a = stamp(items[b - 1]), t_b = stamp(items[b]);
    if (t_b <= t_a || t_b - t_a > gap) continue;
    out.push_back({t_a, t_b, AngleBetween(Quat::Identity(), rotation_ab(items[b - 1], items[b]))});
  }
  return out;
}

// The matches restamped at the times their poses hold (stamp plus
// LidarOdometry::pose_time_offset_ns).
std::vector<ScanMatch> MatchesAtPoseTime(const LidarOdometry& odo) {
  std::vector<ScanMatch> out = odo.matches;
  for (size_t i = 0; i < out.size() && i < odo.pose_time_offset_ns.size(); ++i) {
    out[i].stamp_ns += odo.pose_time_offset_ns[i];
  }
  return out;
}

Quat CameraRelative(const CameraFrame* a, const CameraFrame* b) { return a->board.T_C_B.q * b->board.T_C_B.q.conjugate(); }
Quat LidarRelative(const ScanMatch& a, const ScanMatch& b) { return a.T_L1_Lk.q.conjugate() * b.T_L1_Lk.q; }

}  // namespace

std::vector<RotationInterval> CameraRotationIntervals(const std::vector<const CameraFrame*>& frames,
                                                      double max_gap_s) {
  return Intervals(frames, max_gap_s, [](const CameraFrame* f) { return f->stamp_ns; }, CameraRelative);
}

std::vector<RotationInterval> LidarRotationIntervals(const LidarOdometry& odo, double max_gap_s) {
  return Intervals(MatchesAtPoseTime(odo), max_gap_s, [](const ScanMatch& m) { return m.stamp_ns; }, LidarRelative);
}

StatusOr<HandEyeResult> CameraRotationByHandEye(const std::vector<const CameraFrame*>& frames,
                                                const PoseTrajectory& gyro, double dt_I_C_s,
                                                const HandEyeOptions& options) {
  auto pairs = Pairs(frames, gyro, dt_I_C_s, options.min_gap_s, [](const CameraFrame* f) { return f->stamp_ns; },
                     CameraRelative);
  auto r = HandEyeRotation(pairs, options);
  if (!r.ok()) return r.status().WithContext("camera-IMU rotation (gyro vs board poses)");
  return r;
}

StatusOr<HandEyeResult> LidarRotationByHandEye(const std::vector<ScanMatch>& matches, const PoseTrajectory& gyro,
                                               double dt_I_L_s, const HandEyeOptions& options) {
  auto pairs = Pairs(matches, gyro, dt_I_L_s, options.min_gap_s, [](const ScanMatch& m) { return m.stamp_ns; },
                     LidarRelative);
  auto r = HandEyeRotation(pairs, options);
  if (!r.ok()) return r.status().WithContext("LiDAR-IMU rotation (gyro vs LiDAR odometry)");
  return r;
}

StatusOr<LidarInitialization> InitializeLidarRotation(SensorSource& source, const std::string& topic,
                                                      const TimeFieldSpec& time_field, const PoseTrajectory& gyro,
                                                      const LidarOdometryOptions& options,
                                                      const TimeOffsetSearchOptions& search,
                                                      std::optional<double> fixed_dt_I_L_s,
                                                      const HandEyeOptions& hand_eye) {
  const std::string where = source.path() + " '" + topic + "'";
  LidarInitialization out;
  // dt_I_L from one pass's matches (or held at its prior).
  auto offset = [&](const LidarOdometry& odo) -> Status {
    if (fixed_dt_I_L_s) {
      out.offset = TimeOffsetEstimate{};
      out.offset.dt_s = *fixed_dt_I_L_s;
      return Status::Ok();
    }
    auto e = EstimateTimeOffset(LidarRotationIntervals(odo), gyro, search);
    if (!e.ok()) return e.status().WithContext(where + ": LiDAR clock offset (gyro vs LiDAR odometry)");
    out.offset = *e;
    out.offset_estimated = true;
    return Status::Ok();
  };
  // A failure of the odometry, not of the motion, is named as such.
  auto odometry_says = [&](const char* pass, const LidarOdometry& odo) {
    return std::string("LiDAR odometry (") + pass + ") matched " + std::to_string(odo.matches.size()) + " of " +
           std::to_string(odo.scans) + " sweeps: " + odo.Describe() +
           (odo.matches.size() * 2 < static_cast<size_t>(odo.scans)
                ? "; likely causes: LiDAR noise above what the matcher was told (lidar.range_noise_m), a wrong "
                  "per-point time field, range limits that leave too few points, or a scene without planes"
                : "");
  };
  // As recorded, a fast sweep is smeared by up to a few degrees: the
  // matcher's acceptance is loosened for this first, rough pass.
  LidarOdometryOptions loose = options;
  loose.matcher.min_inlier_fraction = 0.2;
  loose.matcher.max_fitness_m2 = 0.01;
  auto raw = RunLidarOdometry(source, topic, time_field, nullptr, nullptr, loose);
  if (!raw.ok()) return raw.status();
  LOG(INFO) << "LiDAR odometry as recorded: " << raw->Describe();
  if (Status st = offset(*raw); !st.ok()) {
    return st.WithContext(odometry_says("sweeps as recorded", *raw));
  }
  if (out.offset_estimated) LOG(INFO) << "LiDAR clock offset, sweeps as recorded: " << out.offset.Describe();
  auto first = LidarRotationByHandEye(MatchesAtPoseTime(*raw), gyro, out.offset.dt_s, hand_eye);
  if (!first.ok()) return first.status().WithContext(where + ": " + odometry_says("sweeps as recorded", *raw));
  const Pose T_I_L(first->q_I_X, Vec3::Zero());
  LidarOdometryOptions shifted = options;
  shifted.dt_I_L_ns = SecondsToNs(out.offset.dt_s);
  auto deskewed = RunLidarOdometry(source, topic, time_field, &gyro, &T_I_L, shifted);
  if (!deskewed.ok()) return deskewed.status();
  LOG(INFO) << "LiDAR odometry deskewed by the gyro: " << deskewed->Describe();
  if (Status st = offset(*deskewed); !st.ok()) {
    return st.WithContext(odometry_says("sweeps deskewed by the gyro", *deskewed));
  }
  if (out.offset_estimated) LOG(INFO) << "LiDAR clock offset, deskewed sweeps: " << out.offset.Describe();
  auto second = LidarRotationByHandEye(deskewed->matches, gyro, out.offset.dt_s, hand_eye);
  if (!second.ok()) {
    return second.status().WithContext(where + ": " + odometry_says("sweeps deskewed by the gyro", *deskewed));
  }
  LOG(INFO) << "hand-eye R_I_L: " << first->pairs << " pairs, residual " << first->rms_deg << " deg as recorded, "
            << second->rms_deg << " deg deskewed; moved "
            << AngleBetween(first->q_I_X, second->q_I_X) * kDegPerRad << " deg";
  out.rotation = *second;
  out.point_noise_m = deskewed->point_noise_m;
  out.median_residual_m = deskewed->median_residual_m;
  return out;
}

}  // namespace lvicalib
