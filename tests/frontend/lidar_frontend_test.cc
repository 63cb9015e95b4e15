// LiDAR front-end against the simulator's truth, and on real scans.
#include <chrono>
#include <random>

#include <gtest/gtest.h>

#include "io/test_bags.h"
#include "lvicalib/frontend/scan_matcher.h"
#include "lvicalib/frontend/scan_preprocess.h"
#include "lvicalib/sim/sensors.h"

namespace lvicalib {
namespace {

const std::string kConfigs = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/";

struct SimRun {
  sim::Scenario s;
  std::unique_ptr<sim::Timeline> tl;
  std::unique_ptr<sim::RigMotion> motion;
  std::unique_ptr<sim::Scene> scene;
  PoseTrajectory truth;  // T_W_I at 400 Hz, on the IMU clock
};

SimRun MakeRun(const std::string& name) {
  SimRun r;
  r.s = *sim::LoadScenario(kConfigs + name + ".yaml");
  r.tl = std::make_unique<sim::Timeline>(r.s);
  r.motion = std::make_unique<sim::RigMotion>(r.s);
  r.scene = std::make_unique<sim::Scene>(r.s);
  std::vector<StampedPose> poses;
  for (int k = 0; k < r.tl->imu_samples; ++k) {
    poses.push_back({r.tl->StampNs(r.tl->ImuTime(k), 0), r.motion->At(r.tl->ImuTime(k)).T_W_I});
  }
  r.truth = *PoseTrajectory::Create(poses);
  return r;
}

struct MatchStats {
  double median_t = 0, median_r = 0, ms = 0;
  int accepted = 0, total = 0;
};

MatchStats RunMatching(const SimRun& r, MatcherKind kind, bool deskew, int max_scans,
                       bool gates = true) {
  const Pose T_I_L = r.s.T_I_L();
  ScanMatcherOptions o;
  o.kind = kind;
  if (!gates) {  // match everything, to measure the error of distorted scans
    o.min_inlier_fraction = 0;
    o.max_fitness_m2 = o.max_point_fitness_m2 = 1e9;
  }
  ScanToMapMatcher matcher(o);
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  std::vector<double> et, er;
  Pose T_W_L1;
  MatchStats st;
  double total_ms = 0;
  for (int k = 0; k < std::min(r.tl->scans, max_scans); ++k) {
    sim::SimScan sim = sim::SimulateLidarScan(r.s, *r.tl, *r.motion, *r.scene, k);
    if (deskew) EXPECT_TRUE(DeskewScan(r.truth, T_I_L, &sim.scan).ok());
    const PointsL pts = FilterScan(sim.scan, ScanFilterOptions{});
    const Pose T_W_Lk = r.truth.At(sim.scan.stamp_ns) * T_I_L;
    if (k == 0) T_W_L1 = T_W_Lk;
    const Pose truth = T_W_L1.Inverse() * T_W_Lk;
    // The prediction a propagated IMU would give: the truth off by ~3 cm, ~1 deg.
    Vec6 noise;
    for (int i = 0; i < 3; ++i) noise(i) = 0.01 * n(rng);
    for (int i = 3; i < 6; ++i) noise(i) = 0.02 * n(rng);
    const auto t0 = std::chrono::steady_clock::now();
    const ScanMatch m = matcher.Add(sim.scan.stamp_ns, pts, k == 0 ? std::nullopt : std::optional<Pose>(Plus(truth, noise)));
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++st.total;
    if (!m.accepted) { if (st.total - st.accepted < 4) std::printf("  scan %d refused: %s (fitness %.4f)\n", k, m.reason.c_str(), m.fitness_m2); continue; }
    ++st.accepted;
    // Errors over the moving part (after the still start and the ramp).
    if (r.tl->ScanStart(k) < r.s.motion.static_start_s + r.s.motion.ramp_s) continue;
    et.push_back((m.T_L1_Lk.t - truth.t).norm());
    er.push_back(AngleBetween(m.T_L1_Lk.q, truth.q) * 180 / M_PI);
  }
  std::nth_element(et.begin(), et.begin() + et.size() / 2, et.end());
  std::nth_element(er.begin(), er.begin() + er.size() / 2, er.end());
  st.median_t = et[et.size() / 2];
  st.median_r = er[er.size() / 2];
  st.ms = total_ms / st.total;
  std::printf("%-12s %-4s %-12s accepted %3d/%3d  median error %.2f mm %.4f deg  %.1f ms/scan\n",
              r.s.name.c_str(), MatcherKindName(kind).c_str(), deskew ? "deskewed" : "distorted",
              st.accepted, st.total, 1e3 * st.median_t, st.median_r, st.ms);
  return st;
}

TEST(ScanMatching, TrueTrajectoryBothMatchersAndTheEffectOfDeskewing) {
  const SimRun r = MakeRun("short_test");
  const MatchStats p2p = RunMatching(r, MatcherKind::kPointToPlane, true, 1000);
  const MatchStats raw = RunMatching(r, MatcherKind::kPointToPlane, false, 1000, /*gates=*/false);
  // PCL's matchers on the first 40 sweeps (slow: measured, not the default).
  const MatchStats gicp = RunMatching(r, MatcherKind::kGicp, true, 40);
  const MatchStats ndt = RunMatching(r, MatcherKind::kNdt, true, 40);
  EXPECT_LE(p2p.median_t, 0.01);
  EXPECT_LE(p2p.median_r, 0.1);
  EXPECT_GE(p2p.accepted, p2p.total * 9 / 10);
  // Deskewing measurably improves the match: the distorted sweeps match
  // several times worse (and most fail the gates when they are on).
  EXPECT_GT(raw.median_t, 3 * p2p.median_t);
  EXPECT_GT(raw.median_r, 3 * p2p.median_r);
  EXPECT_GE(gicp.accepted, 1);
  EXPECT_GE(ndt.accepted, 1);
}

}  // namespace
}  // namespace lvicalib
