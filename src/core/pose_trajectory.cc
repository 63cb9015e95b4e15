#include "lvicalib/pose_trajectory.h"

#include <algorithm>

namespace lvicalib {

StatusOr<PoseTrajectory> PoseTrajectory::Create(std::vector<StampedPose> poses) {
  for (size_t i = 1; i < poses.size(); ++i) {
    if (poses[i].t_ns <= poses[i - 1].t_ns) {
      return Status::Error("pose " + std::to_string(i) + " at " + std::to_string(poses[i].t_ns) +
                           " ns is not after pose " + std::to_string(i - 1) + " at " +
                           std::to_string(poses[i - 1].t_ns) + " ns");
    }
  }
  PoseTrajectory traj;
  traj.poses_ = std::move(poses);
  return traj;
}

Pose PoseTrajectory::At(int64_t t_ns) const {
  CHECK(Covers(t_ns)) << "t = " << t_ns << " ns outside the trajectory [" << start_ns() << ", "
                      << end_ns() << "] ns";
  const auto it = std::lower_bound(
      poses_.begin(), poses_.end(), t_ns,
      [](const StampedPose& p, int64_t t) { return p.t_ns < t; });
  if (it->t_ns == t_ns) {
    return it->T_W_B;
  }
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  return InterpolateAt(a.t_ns, a.T_W_B, b.t_ns, b.T_W_B, t_ns);
}

}  // namespace lvicalib
