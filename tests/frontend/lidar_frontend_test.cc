// LiDAR front-end against the simulator's truth, and on real scans.
#include <array>
#include <chrono>
#include <cmath>
#include <set>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <random>

#include <gtest/gtest.h>

#include "frontend/board_test_util.h"
#include "io/test_bags.h"
#include "lvicalib/frontend/scan_matcher.h"
#include "lvicalib/frontend/scan_preprocess.h"
#include "lvicalib/sim/sensors.h"

namespace lvicalib {
namespace {
using testing::PerturbedPrediction;
using testing::XyzOf;

const std::string kConfigs = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/";

struct SimRun {
  sim::Scenario s;
  std::unique_ptr<sim::Timeline> tl;
  std::unique_ptr<sim::RigMotion> motion;
  std::unique_ptr<sim::Scene> scene;
  PoseTrajectory truth;  // T_W_I at 400 Hz, on the IMU clock
};

SimRun MakeRun(const std::string& name, double range_noise_m = -1) {
  SimRun r;
  r.s = *sim::LoadScenario(kConfigs + name + ".yaml");
  if (range_noise_m > 0) r.s.lidar.range_noise_m = range_noise_m;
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
  double median_t = 0, median_r = 0, ms = 0, point_noise_m = 0;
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
  std::optional<ScanToMapMatcher> matcher;  // made at the first sweep, for its ring count
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  std::vector<double> et, er;
  Pose T_W_L1;
  MatchStats st;
  double total_ms = 0;
  for (int k = 0; k < std::min(r.tl->scans, max_scans); ++k) {
    sim::SimScan sim = sim::SimulateLidarScan(r.s, *r.tl, *r.motion, *r.scene, k);
    if (deskew) {
      EXPECT_TRUE(DeskewScan(r.truth, T_I_L, &sim.scan).ok());
    }
    if (k == 0) o = MatcherOptionsFor(sim.scan, o);
    if (!matcher) matcher.emplace(o);
    const PointsL pts = FilterScan(sim.scan, ScanFilterOptions{});
    const Pose T_W_Lk = r.truth.At(sim.scan.stamp_ns) * T_I_L;
    if (k == 0) T_W_L1 = T_W_Lk;
    const Pose truth = T_W_L1.Inverse() * T_W_Lk;
    // The prediction a propagated IMU would give: the truth off by ~3 cm, ~1 deg.
    Vec6 noise;
    for (int i = 0; i < 3; ++i) noise(i) = 0.01 * n(rng);
    for (int i = 3; i < 6; ++i) noise(i) = 0.02 * n(rng);
    const auto t0 = std::chrono::steady_clock::now();
    const ScanMatch m = matcher->Add(sim.scan.stamp_ns, pts, k == 0 ? std::nullopt : std::optional<Pose>(Plus(truth, noise)));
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
  st.point_noise_m = matcher ? matcher->point_noise_m() : 0.0;
  std::printf("%-12s %4.0f mm %-4s %-12s accepted %3d/%3d  median error %.2f mm %.4f deg  %.1f ms/scan"
              "  (point noise %.1f mm)\n",
              r.s.name.c_str(), 1e3 * r.s.lidar.range_noise_m, MatcherKindName(kind).c_str(),
              deskew ? "deskewed" : "distorted", st.accepted, st.total, 1e3 * st.median_t, st.median_r, st.ms,
              1e3 * (matcher ? matcher->point_noise_m() : 0.0));
  return st;
}

// Real sensor noise (VLP-16: 3 cm; Ouster OS1: 1.5-5 cm): with the noise
// measured on the first sweep, at least 98 % of the sweeps match; the median
// rotation error grows no faster than twice the noise ratio to 1 cm; the
// median translation error stays within twice the noise ratio or a quarter
// of the measured point noise, whichever is larger (measured: the 32-ring
// suite's 0.2 mm at 1 cm grows to 2.8 mm at 3 cm, 14x for a ratio of 3).
TEST(ScanMatching, RangeNoiseOfRealSensors) {
  for (const char* name : {"short_test", "vlp16"}) {
    const MatchStats base = RunMatching(MakeRun(name, 0.01), MatcherKind::kPointToPlane, true, 1000);
    for (double noise : {0.03, 0.05}) {
      const MatchStats st = RunMatching(MakeRun(name, noise), MatcherKind::kPointToPlane, true, 1000);
      EXPECT_GE(st.accepted, (st.total * 98 + 99) / 100) << name << " at " << noise << " m";
      const double ratio = noise / 0.01;
      EXPECT_LE(st.median_t, std::max(2 * ratio * base.median_t, 0.25 * st.point_noise_m)) << name << " at " << noise;
      EXPECT_LE(st.median_r, 2 * ratio * base.median_r) << name << " at " << noise << " m";
    }
  }
}

// The isolated-point filter against its plain definition, in point order:
// a point is kept when at least 2 of the 26 voxels around its own are
// occupied.
TEST(ScanFilter, IsolatedPointsAgainstTheirDefinition) {
  const SimRun r = MakeRun("short_test", 0.03);
  ScanFilterOptions no_filter;
  no_filter.voxel_m = 0;
  const PointsL down = VoxelDownsample(FilterScan(
      sim::SimulateLidarScan(r.s, *r.tl, *r.motion, *r.scene, 3).scan, no_filter), 0.05);
  ASSERT_GT(down.size(), 1000u);
  auto key = [](const Eigen::Vector3f& p) {
    return std::array<int, 3>{static_cast<int>(std::floor(p.x() / 0.05f)), static_cast<int>(std::floor(p.y() / 0.05f)),
                              static_cast<int>(std::floor(p.z() / 0.05f))};
  };
  std::set<std::array<int, 3>> occupied;
  for (const auto& p : down) occupied.insert(key(p));
  PointsL expected;
  for (const auto& p : down) {
    const auto k = key(p);
    int n = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          n += (dx || dy || dz) && occupied.count({k[0] + dx, k[1] + dy, k[2] + dz});
    if (n >= 2) expected.push_back(p);
  }
  const PointsL kept = RemoveIsolatedPoints(down, 0.05, 2);
  EXPECT_LT(kept.size(), down.size());
  EXPECT_EQ(kept, expected);
}

// The voxel filter against its plain definition: one point per voxel with
// at least min_points points, their mean (summed in point order), the
// voxels in first-seen order; over negative coordinates and more voxels
// than the index first holds.
TEST(ScanFilter, VoxelDownsampleAgainstItsDefinition) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-30.0f, 30.0f);
  PointsL points;
  for (int i = 0; i < 200000; ++i) points.emplace_back(u(rng), u(rng), 0.1f * u(rng));
  for (int i = 0; i < 5000; ++i) points.push_back(points[i] + Eigen::Vector3f(0.001f, 0, 0));  // shared voxels
  for (int min_points : {1, 2}) {
    const float inv = static_cast<float>(1.0 / 0.1);
    std::map<std::array<int, 3>, std::pair<Eigen::Vector3f, int>> sums;
    std::vector<std::array<int, 3>> order;
    for (const auto& p : points) {
      const std::array<int, 3> k{static_cast<int>(std::floor(p.x() * inv)), static_cast<int>(std::floor(p.y() * inv)),
                                 static_cast<int>(std::floor(p.z() * inv))};
      auto [it, inserted] = sums.try_emplace(k, Eigen::Vector3f::Zero(), 0);
      if (inserted) order.push_back(k);
      it->second.first += p;
      ++it->second.second;
    }
    PointsL expected;
    for (const auto& k : order) {
      const auto& v = sums[k];
      if (v.second >= min_points) expected.push_back(v.first / static_cast<float>(v.second));
    }
    // The same bytes on any number of threads.
    for (int threads : {1, 2, 3}) {
      const PointsL down = VoxelDownsample(points, 0.1, min_points, threads);
      ASSERT_GT(down.size(), 1000u);
      EXPECT_EQ(down, expected) << "min_points " << min_points << ", threads " << threads;
    }
  }
  const PointsL down = VoxelDownsample(points, 0.1);
  const PointsL one = RemoveIsolatedPoints(down, 0.3, 2, 1);
  EXPECT_LT(one.size(), down.size());
  EXPECT_GT(one.size(), down.size() / 2);
  for (int threads : {2, 3}) EXPECT_EQ(RemoveIsolatedPoints(down, 0.3, 2, threads), one) << threads << " threads";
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

// The batch's re-matching against a map placed by a trajectory
// (BatchOptions::rematch_map): with the true trajectory the map does not
// drift, so its matches are several times closer to the truth than the
// odometry's, whose map takes each keyframe at its own matched pose; and a
// sweep taken out of the map again leaves it as it was.
TEST(ScanMatching, AMapPlacedByTheTrajectoryDoesNotDrift) {
  const SimRun r = MakeRun("vlp16");
  const Pose T_I_L = r.s.T_I_L();
  const int sweeps = std::min(r.tl->scans, 120);
  std::vector<PointsL> points;
  std::vector<Pose> truth;  // T_L1_Lk
  std::vector<int64_t> stamps;
  ScanMatcherOptions o;
  for (int k = 0; k < sweeps; ++k) {
    sim::SimScan sim = sim::SimulateLidarScan(r.s, *r.tl, *r.motion, *r.scene, k);
    ASSERT_TRUE(DeskewScan(r.truth, T_I_L, &sim.scan).ok());
    if (k == 0) o = MatcherOptionsFor(sim.scan, o);
    points.push_back(FilterScan(sim.scan, ScanFilterOptions{}));
    const Pose T_W_Lk = r.truth.At(sim.scan.stamp_ns) * T_I_L;
    truth.push_back(k == 0 ? Pose() : (r.truth.At(stamps[0]) * T_I_L).Inverse() * T_W_Lk);
    stamps.push_back(sim.scan.stamp_ns);
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  // The moving part only (after the still start and the ramp).
  auto moving = [&](int k) { return r.tl->ScanStart(k) >= r.s.motion.static_start_s + r.s.motion.ramp_s; };
  // The odometry, predicted by the truth.
  std::vector<double> odo_t, odo_r;
  {
    ScanToMapMatcher m(o);
    for (int k = 0; k < sweeps; ++k) {
      const ScanMatch s = m.Add(stamps[k], points[k], k == 0 ? std::nullopt : std::optional<Pose>(truth[k]));
      if (k == 0 || !s.accepted || !moving(k)) continue;
      odo_t.push_back((s.T_L1_Lk.t - truth[k].t).norm());
      odo_r.push_back(AngleBetween(s.T_L1_Lk.q, truth[k].q) * 180 / M_PI);
    }
  }
  // The map of every fifth sweep at its true pose; each sweep matched
  // against the others.
  std::vector<double> map_t, map_r;
  ScanToMapMatcher m(o);
  ASSERT_TRUE(m.Add(stamps[0], points[0], std::nullopt).accepted);
  for (int k = 5; k < sweeps; k += 5) m.AddToMap(points[k], truth[k]);
  m.FreezeMap();
  const ScanMatch before = m.Add(stamps[3], points[3], truth[3]);
  m.AddToMap(points[3], truth[3]);
  m.RemoveFromMap(points[3], truth[3]);
  const ScanMatch after = m.Add(stamps[3], points[3], truth[3]);
  ASSERT_TRUE(before.accepted && after.accepted);
  EXPECT_LT(Minus(before.T_L1_Lk, after.T_L1_Lk).norm(), 1e-9) << "a sweep added and taken out again changed the map";
  for (int k = 1; k < sweeps; ++k) {
    const bool keyframe = k % 5 == 0;
    if (keyframe) m.RemoveFromMap(points[k], truth[k]);
    const ScanMatch s = m.Add(stamps[k], points[k], truth[k]);
    if (keyframe) m.AddToMap(points[k], truth[k]);
    if (!s.accepted || !moving(k)) continue;
    map_t.push_back((s.T_L1_Lk.t - truth[k].t).norm());
    map_r.push_back(AngleBetween(s.T_L1_Lk.q, truth[k].q) * 180 / M_PI);
  }
  ASSERT_GE(odo_t.size(), 50u);
  ASSERT_GE(map_t.size(), odo_t.size());
  std::printf("VLP-16, 2 cm: median error odometry %.2f mm %.4f deg, map placed by the truth %.2f mm %.4f deg\n",
              1e3 * median(odo_t), median(odo_r), 1e3 * median(map_t), median(map_r));
  EXPECT_LT(median(map_t), median(odo_t) / 3);
  EXPECT_LT(median(map_r), median(odo_r) / 3);
}

}  // namespace
}  // namespace lvicalib

#include "lvicalib/frontend/board_plane.h"
#include "lvicalib/io/pcd_reader.h"
#include "lvicalib/io/pointcloud_decoder.h"

#include <Eigen/Eigenvalues>

namespace lvicalib {
namespace {

TEST(BoardPlane, SimulatedBoardWithTheTrueTrajectory) {
  const SimRun r = MakeRun("paper_suite");
  const Pose T_I_L = r.s.T_I_L();
  std::mt19937 rng(5);
  std::vector<double> angles, dists;
  int found = 0, tried = 0;
  for (int k = 40; k < r.tl->scans; k += 45) {
    sim::SimScan sim = sim::SimulateLidarScan(r.s, *r.tl, *r.motion, *r.scene, k);
    ASSERT_TRUE(DeskewScan(r.truth, T_I_L, &sim.scan).ok());
    std::vector<Vec3> pts;
    for (const auto& p : sim.scan.points) pts.push_back(p.p_L.cast<double>());
    const Pose T_W_L = r.truth.At(sim.scan.stamp_ns) * T_I_L;
    const Pose T_L_B = T_W_L.Inverse() * r.scene->T_W_B();
    const Vec3 centre_B(0.5 * (r.scene->board_x_min() + r.scene->board_x_max()),
                        0.5 * (r.scene->board_y_min() + r.scene->board_y_max()), 0);
    // True plane in L, normal towards the LiDAR.
    Vec3 n_true = T_L_B.R().col(2);
    double d_true = -n_true.dot(T_L_B.t);
    if (d_true < 0) {
      n_true = -n_true;
      d_true = -d_true;
    }
    const Pose T_L_Bc_true = T_L_B * Pose(Quat::Identity(), centre_B);
    BoardPrediction pred{PerturbedPrediction(T_L_Bc_true.t, T_L_Bc_true.R().col(2), T_L_Bc_true.R().col(0),
                                             rng, 0.05, 3.0),
                         r.scene->board_x_max() - r.scene->board_x_min(),
                         r.scene->board_y_max() - r.scene->board_y_min()};
    ++tried;
    auto got = ExtractBoardPlane(pts, pred, BoardPlaneOptions{});
    if (!got.ok()) {
      std::printf("  scan %d: %s\n", k, got.status().message().c_str());
      continue;
    }
    ++found;
    angles.push_back(std::acos(std::min(1.0, got->n_L.dot(n_true))) * 180 / M_PI);
    dists.push_back(std::abs(got->d_L - d_true));
  }
  ASSERT_GE(found, tried * 8 / 10);
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  std::nth_element(dists.begin(), dists.begin() + dists.size() / 2, dists.end());
  std::printf("simulated board planes: %d of %d found, median normal error %.3f deg, distance %.2f mm\n",
              found, tried, angles[angles.size() / 2], 1e3 * dists[dists.size() / 2]);
  EXPECT_LE(angles[angles.size() / 2], 0.3);
  EXPECT_LE(dists[dists.size() / 2], 3e-3);
}

// A small board on a stand (random rig 2's: 0.54 x 0.36 m at 2.7 m, a
// 25 mm pole below it in its plane) seen 35 degrees off its normal by a
// 64-ring LiDAR with 1.6 cm of range noise, rays cast on both. The pole's
// points pass every distance test; left in, they tilt the fitted normal
// the same way in every sweep (that rig's joint smoothed NEES was 114 of
// 14). The outline placed on the points keeps them out.
TEST(BoardPlane, AStandBelowTheBoardIsLeftOutOfTheFit) {
  const double width = 0.54, height = 0.36, radius = 0.025, pole = 1.0, sigma_r = 0.016;
  // The board's centre frame in L: 2.7 m ahead, turned 35 degrees about L's z;
  // its y axis points down, the pole runs from its lower edge along +y.
  const Mat3 R_L_B = (Eigen::AngleAxisd(35 * M_PI / 180, Vec3::UnitZ()) *
                      Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()) * Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()))
                         .toRotationMatrix();
  const Pose T_L_Bc(Quat(R_L_B), Vec3(2.7, 0.3, 0.2));
  const Vec3 n = R_L_B.col(2), x = R_L_B.col(0), y = R_L_B.col(1);
  ASSERT_NEAR(std::abs(y.z()), 1.0, 1e-9);
  const Vec3 pole_base = T_L_Bc.t + 0.5 * height * y;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, sigma_r);
  double sum_tilt[2] = {0, 0};
  size_t pole_left_in = 0;
  const int sweeps = 20;
  for (int k = 0; k < sweeps; ++k) {
    std::vector<Vec3> pts;
    for (double el = -12.0; el <= 12.0; el += 0.42) {        // 64 rings over 26.9 degrees
      for (double az = -25.0; az <= 25.0; az += 0.35) {
        const double e = el * M_PI / 180, a = az * M_PI / 180;
        const Vec3 b(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
        double t = std::numeric_limits<double>::infinity();
        // The board: n.(p - c) = 0 inside its outline.
        const double tb = n.dot(T_L_Bc.t) / n.dot(b);
        const Vec3 q = tb * b - T_L_Bc.t;
        if (tb > 0 && std::abs(x.dot(q)) <= 0.5 * width && std::abs(y.dot(q)) <= 0.5 * height) t = tb;
        // The pole: |(p - base) - ((p - base).y) y| = radius, 0 <= (p - base).y <= pole.
        const Vec3 bp = b - b.dot(y) * y, cp = -pole_base - (-pole_base).dot(y) * y;
        const double A = bp.squaredNorm(), B = 2 * bp.dot(cp), C = cp.squaredNorm() - radius * radius;
        const double disc = B * B - 4 * A * C;
        if (disc >= 0) {
          const double tp = (-B - std::sqrt(disc)) / (2 * A);
          const double along = (tp * b - pole_base).dot(y);
          if (tp > 0 && tp < t && along >= 0 && along <= pole) t = tp;
        }
        if (std::isfinite(t)) pts.push_back((t + noise(rng)) * b);
      }
    }
    BoardPrediction pred{Pose(T_L_Bc.q, T_L_Bc.t + 0.03 * x - 0.02 * y), width, height};  // 3.6 cm off
    BoardPlaneOptions with, without;
    without.trim_to_outline = false;
    auto a = ExtractBoardPlane(pts, pred, with);
    auto b = ExtractBoardPlane(pts, pred, without);
    ASSERT_TRUE(a.ok()) << a.status().message();
    ASSERT_TRUE(b.ok()) << b.status().message();
    // The normal's tilt towards y (the pole's direction) and x, in degrees.
    sum_tilt[0] += std::asin(a->n_L.dot(y) * (a->n_L.dot(n) < 0 ? -1 : 1)) * 180 / M_PI;
    sum_tilt[1] += std::asin(b->n_L.dot(y) * (b->n_L.dot(n) < 0 ? -1 : 1)) * 180 / M_PI;
    // Beyond the outline's margin (4 sigma_r sin(theta) at most 4 sigma_r).
    for (const Vec3& p : a->inliers) pole_left_in += (p - T_L_Bc.t).dot(y) > 0.5 * height + 4 * sigma_r;
  }
  const double tilt_trimmed = sum_tilt[0] / sweeps, tilt_untrimmed = sum_tilt[1] / sweeps;
  std::printf("board on a stand: mean tilt towards the pole %.3f deg with the outline, %.3f deg without; "
              "%zu pole points beyond the margin left in over %d sweeps\n",
              tilt_trimmed, tilt_untrimmed, pole_left_in, sweeps);
  EXPECT_GT(std::abs(tilt_untrimmed), 0.1) << "the pole should bias an untrimmed fit";
  EXPECT_LT(std::abs(tilt_trimmed), std::abs(tilt_untrimmed) / 4);
  EXPECT_EQ(pole_left_in, 0u);
}

TEST(BoardPlane, EmptyTinyAndOutOfRangeCloudsAreSkippedWithAReason) {
  BoardPrediction pred{Pose(Quat::Identity(), Vec3(3, 0, 0)), 1.0, 0.8};
  auto empty = ExtractBoardPlane({}, pred, BoardPlaneOptions{});
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("only 0 points near the predicted board"), std::string::npos);
  std::vector<Vec3> far;
  for (int i = 0; i < 500; ++i) far.emplace_back(30 + 0.01 * i, 0.002 * i, 0.5);
  auto out = ExtractBoardPlane(far, pred, BoardPlaneOptions{});
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.status().message().find("near the predicted board"), std::string::npos);
  // A wall much larger than the board in the region is refused by size.
  std::vector<Vec3> wall;
  for (int a = -40; a <= 40; ++a)
    for (int b = -40; b <= 40; ++b) wall.emplace_back(3.0, 0.02 * a, 0.02 * b);
  BoardPrediction facing{Pose(ExpQuat<double>(Vec3(0, M_PI / 2, 0)), Vec3(3, 0, 0)), 0.5, 0.4};
  BoardPlaneOptions loose;
  loose.margin_m = 0.6;
  auto big = ExtractBoardPlane(wall, facing, loose);
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.status().message().find("larger than"), std::string::npos) << big.status().message();
}

}  // namespace
}  // namespace lvicalib

namespace lvicalib {
namespace {

/// A constant-rate trajectory of the LiDAR itself (T_I_L = I): yawing at
/// 1 rad/s while moving at 1 m/s along x, sampled at 400 Hz.
PoseTrajectory ConstantTwist(int64_t t0_ns, int64_t t1_ns) {
  std::vector<StampedPose> poses;
  for (int64_t t = t0_ns; t <= t1_ns + 2500000; t += 2500000) {
    const double s = NsToSeconds(t - t0_ns);
    poses.push_back({t, Pose(ExpQuat<double>(Vec3(0, 0, s)), Vec3(s, 0, 0))});
  }
  return *PoseTrajectory::Create(poses);
}

void CheckDeskewOfRealSweep(const std::string& pcd, int64_t stamp_ns, const std::string& time_field) {
  auto raw = ReadPcd(pcd);
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  auto scan = DecodeCloud(*raw, TimeFieldSpec{}, stamp_ns);
  ASSERT_TRUE(scan.ok()) << scan.status().message();
  ASSERT_GT(scan->points.size(), 1000u);
  int32_t lo = INT32_MAX, hi = INT32_MIN;
  for (const auto& p : scan->points) {
    lo = std::min(lo, p.dt_ns);
    hi = std::max(hi, p.dt_ns);
  }
  const LidarScan before = *scan;
  // The trajectory starts before the sweep's earliest point.
  const PoseTrajectory traj = ConstantTwist(stamp_ns + lo - 10000000, stamp_ns + hi + 10000000);
  ASSERT_TRUE(DeskewScan(traj, Pose(), &*scan).ok());
  const Pose T_W_Lk = traj.At(stamp_ns);
  double max_err = 0, max_move = 0;
  for (size_t i = 0; i < before.points.size(); ++i) {
    const auto& p = before.points[i];
    // Expected: T_Lk_Lp p with the analytic twist over the point's own dt.
    const Pose T_W_Lp = traj.At(stamp_ns + p.dt_ns);
    const Vec3 expected = (T_W_Lk.Inverse() * T_W_Lp) * p.p_L.cast<double>();
    max_err = std::max(max_err, (scan->points[i].p_L.cast<double>() - expected).norm());
    max_move = std::max(max_move, (scan->points[i].p_L - p.p_L).norm() * 1.0);
    ASSERT_EQ(scan->points[i].dt_ns, 0);
  }
  std::printf("%s: %zu points, per-point times %.2f .. %.2f ms ('%s'); deskew moved points up to %.3f m, "
              "%.1e m from the analytic motion\n",
              pcd.substr(pcd.rfind('/') + 1).c_str(), before.points.size(), lo * 1e-6, hi * 1e-6,
              time_field.c_str(), max_move, max_err);
  EXPECT_LT(max_err, 1e-4);  // float32 points
  EXPECT_GT(max_move, 1e-3);
}

TEST(Deskew, RealSweepsWithTheirOwnPerPointTimes) {
  const std::string real = std::string(LVICALIB_TEST_DATA_DIR) + "/real/";
  // Nebula VLP-16: uint32 ns 'time_stamp' relative to the header stamp.
  CheckDeskewOfRealSweep(real + "nebula_vlp16_scan/1673400472138016708.pcd", 1673400472138016708, "time_stamp");
  // OpenCalib 64-beam: float64 absolute 'timestamp'; stamped at the sweep start.
  const std::string sweep = real + "opencalib_lidar64_ins/top_center_lidar/2021-10-26-16-21-29-468.pcd";
  auto raw = ReadPcd(sweep);
  ASSERT_TRUE(raw.ok());
  double t_min = 1e300;
  uint32_t off = 0;
  for (const auto& f : raw->layout.fields)
    if (f.name == "timestamp") off = f.offset;
  for (size_t i = 0; i < size_t(raw->layout.width) * raw->layout.height; ++i) {
    double t;
    std::memcpy(&t, raw->data.data() + i * raw->layout.point_step + off, 8);
    t_min = std::min(t_min, t);
  }
  CheckDeskewOfRealSweep(sweep, static_cast<int64_t>(t_min * 1e6) * 1000, "timestamp");
}

TEST(Deskew, RefusesAScanOutsideTheTrajectory) {
  LidarScan scan;
  scan.stamp_ns = 10 * kNsPerSecond;
  scan.points.resize(3);
  scan.points[2].dt_ns = 50000000;
  const PoseTrajectory traj = ConstantTwist(0, 10 * kNsPerSecond + 10000000);
  const Status st = DeskewScan(traj, Pose(), &scan);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("not covered by the trajectory"), std::string::npos);
  EXPECT_EQ(scan.points[2].dt_ns, 50000000);  // untouched
}

}  // namespace
}  // namespace lvicalib

namespace lvicalib {
namespace {

TEST(ScanFilter, RangeVoxelAndIsolatedPointRemoval) {
  LidarScan scan;
  // A 2 x 2 m wall at x = 3 m sampled every 2 cm, plus 50 isolated returns in
  // the air and points too close and too far.
  for (int a = 0; a < 100; ++a)
    for (int b = 0; b < 100; ++b) {
      LidarPoint p;
      p.p_L = Eigen::Vector3f(3.0f, -1.0f + 0.02f * a, -1.0f + 0.02f * b);
      scan.points.push_back(p);
    }
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 50; ++i) {
    LidarPoint p;
    p.p_L = Eigen::Vector3f(1.5f + 0.5f * u(rng), 1.5f * u(rng), 1.5f * u(rng)) * (1.0f + 0.3f * i / 50.0f);
    scan.points.push_back(p);
  }
  LidarPoint close, far;
  close.p_L = Eigen::Vector3f(0.1f, 0, 0);
  far.p_L = Eigen::Vector3f(500, 0, 0);
  scan.points.push_back(close);
  scan.points.push_back(far);
  ScanFilterOptions o;
  const PointsL out = FilterScan(scan, o);
  int wall = 0, air = 0;
  for (const auto& p : out) {
    EXPECT_GT(p.norm(), o.min_range_m);
    EXPECT_LT(p.norm(), o.max_range_m);
    (std::abs(p.x() - 3.0f) < 0.06f ? wall : air)++;
  }
  // The wall downsampled to ~10 cm (20 x 20 voxels, edges included), the
  // isolated returns gone.
  EXPECT_GE(wall, 380);
  EXPECT_LE(wall, 441);
  EXPECT_LE(air, 2);
  o.min_neighbours = 0;
  int air_kept = 0;
  for (const auto& p : FilterScan(scan, o)) air_kept += std::abs(p.x() - 3.0f) >= 0.06f;
  EXPECT_GE(air_kept, 45);
}

}  // namespace
}  // namespace lvicalib
