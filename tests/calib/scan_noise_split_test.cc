// SplitScanNoise (src/calib/batch_problem.h): a scan-pose error series of
// known white and random-walk parts, split back into the two.
#include <random>

#include <gtest/gtest.h>

#include "src/calib/batch_problem.h"

namespace lvicalib {
namespace {

// N sweeps at identity poses, sweep k's pose against the first drawn with
// white noise of variance `white` and a walk with steps of variance
// `drift` (both in units of the matcher's covariance C, itself anisotropic);
// `smooth`: the walk integrated once more (a smooth error, whose increments
// are positively correlated).
struct Series {
  std::vector<TrajectoryNode> nodes;
  Observations obs;
  State s;
};
Series MakeSeries(int n, double white, double drift, unsigned seed, bool smooth = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  Series out;
  Mat6 C = Mat6::Zero();
  C.diagonal() << 1e-6, 2e-6, 4e-6, 1e-5, 3e-5, 2e-5;  // rad^2, m^2
  const Vec6 sd = C.diagonal().cwiseSqrt();
  Vec6 walk = Vec6::Zero(), integral = Vec6::Zero();
  for (int k = 0; k < n; ++k) {
    TrajectoryNode node;
    node.t_ns = static_cast<int64_t>(k) * 100000000;
    node.scan_stamp_ns = node.t_ns;
    out.nodes.push_back(node);
    Vec6 e = Vec6::Zero();
    if (k > 0) {
      for (int i = 0; i < 6; ++i) walk(i) += std::sqrt(drift) * sd(i) * N(rng);
      integral += 0.01 * walk;
      const Vec6& slow = smooth ? integral : walk;
      for (int i = 0; i < 6; ++i) e(i) = slow(i) + std::sqrt(white) * sd(i) * N(rng);
    }
    ScanPoseObservation m;
    m.reference_node = 0;
    m.node = k;
    m.T_Lref_Lk = Pose(ExpQuat<double>(Vec3(e.head<3>())), e.tail<3>());
    m.covariance = C;
    out.obs.scans.push_back(m);
  }
  out.obs.first_scan_node = 0;
  out.s.From(out.nodes, Pose(), Pose(), Vec3(0, 0, -9.81), 0, 0);
  return out;
}

TEST(SplitScanNoise, RecoversTheWhiteAndTheWalkParts) {
  for (const auto& [white, drift] : {std::pair{0.8, 0.1}, std::pair{0.5, 0.5}, std::pair{1.0, 0.02}}) {
    const Series x = MakeSeries(3000, white, drift, 7);
    const ScanNoiseSplit split = SplitScanNoise(x.obs, x.s, x.nodes);
    ASSERT_TRUE(split.ok) << split.why;
    EXPECT_EQ(split.sweeps, 2999);
    // 3 axes x 3000 increments: the variances' relative 1-sigma is a few %.
    EXPECT_NEAR(split.white_rotation, white, 0.1 * white);
    EXPECT_NEAR(split.white_translation, white, 0.1 * white);
    EXPECT_NEAR(split.drift_rotation, drift, 0.1 * white + 0.1 * drift);
    EXPECT_NEAR(split.drift_translation, drift, 0.1 * white + 0.1 * drift);
  }
}

TEST(SplitScanNoise, RefusesASeriesWithoutPerSweepNoiseOrTooShort) {
  // A smooth error alone: its increments are positively correlated, so
  // there is no white part to split off.
  const Series walk = MakeSeries(2000, 0.0, 0.5, 3, true);
  const ScanNoiseSplit a = SplitScanNoise(walk.obs, walk.s, walk.nodes);
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.why.find("no per-sweep noise"), std::string::npos) << a.why;
  const Series tiny = MakeSeries(3, 1.0, 0.1, 3);
  const ScanNoiseSplit b = SplitScanNoise(tiny.obs, tiny.s, tiny.nodes);
  EXPECT_FALSE(b.ok);
  EXPECT_NE(b.why.find("fewer than 4 scan poses"), std::string::npos) << b.why;
}

}  // namespace
}  // namespace lvicalib
