// A time-stamped pose sequence T_W_B(t) that answers poses between its
// samples by interpolation on SO(3) x R^3 (lie.h). Used wherever a trajectory
// is queried at arbitrary times: motion compensation, ground truth, tests.
#pragma once

#include <cstdint>
#include <vector>

#include "lvicalib/lie.h"
#include "lvicalib/status.h"

namespace lvicalib {

struct StampedPose {
  int64_t t_ns = 0;
  Pose T_W_B;
};

class PoseTrajectory {
 public:
  PoseTrajectory() = default;
  /// Stamps must strictly increase; fails naming the first offending index.
  static StatusOr<PoseTrajectory> Create(std::vector<StampedPose> poses);

  bool empty() const { return poses_.empty(); }
  size_t size() const { return poses_.size(); }
  int64_t start_ns() const { return poses_.front().t_ns; }
  int64_t end_ns() const { return poses_.back().t_ns; }
  const std::vector<StampedPose>& poses() const { return poses_; }

  /// True when t_ns lies in [start_ns, end_ns].
  bool Covers(int64_t t_ns) const {
    return !poses_.empty() && t_ns >= start_ns() && t_ns <= end_ns();
  }
  /// The interpolated pose at t_ns; CHECKs that Covers(t_ns).
  Pose At(int64_t t_ns) const;

 private:
  std::vector<StampedPose> poses_;
};

}  // namespace lvicalib
