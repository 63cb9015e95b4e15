#include "lvicalib/pose_trajectory.h"

#include <gtest/gtest.h>

namespace lvicalib {
namespace {

TEST(PoseTrajectory, RejectsNonIncreasingStamps) {
  std::vector<StampedPose> poses = {{10, Pose()}, {20, Pose()}, {20, Pose()}};
  auto traj = PoseTrajectory::Create(poses);
  ASSERT_FALSE(traj.ok());
  EXPECT_NE(traj.status().message().find("pose 2"), std::string::npos) << traj.status().message();
}

TEST(PoseTrajectory, InterpolatesAUniformRotation) {
  // Rotation about z at 1 rad/s, translation at 1 m/s along x: samples every
  // 0.1 s reproduce the motion exactly in between.
  std::vector<StampedPose> poses;
  for (int k = 0; k <= 10; ++k) {
    const double t = 0.1 * k;
    poses.push_back({static_cast<int64_t>(k) * 100000000,
                     Pose(ExpQuat<double>(Vec3(0, 0, t)), Vec3(t, 0, 0))});
  }
  auto traj = PoseTrajectory::Create(poses);
  ASSERT_TRUE(traj.ok());
  EXPECT_TRUE(traj->Covers(0));
  EXPECT_FALSE(traj->Covers(1000000001));
  const Pose p = traj->At(537000000);
  EXPECT_LT(AngleBetween(p.q, ExpQuat<double>(Vec3(0, 0, 0.537))), 1e-12);
  EXPECT_LT((p.t - Vec3(0.537, 0, 0)).norm(), 1e-12);
  EXPECT_LT(AngleBetween(traj->At(300000000).q, poses[3].T_W_B.q), 1e-15);
}

}  // namespace
}  // namespace lvicalib
