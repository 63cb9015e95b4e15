#include "sweep_rematch.h"

#include <algorithm>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "lvicalib/imu_integration.h"
#include "lvicalib/progress.h"
#include "lvicalib/residuals/lidar_imu_pose.h"

namespace lvicalib {
namespace {

// How far before the first node the smoothed trajectory reaches, ns: four
// times BatchOptions' default bound on the offsets' move (5 ms), so a sweep
// placed at the first node still deskews after its offset moved earlier.
constexpr int64_t kExtrapolateBeforeFirstNodeNs = 20000000;

}  // namespace

StatusOr<PoseTrajectory> SmoothedTrajectory(const State& s, const std::vector<TrajectoryNode>& nodes,
                                            const std::vector<ImuSample>& imu) {
  std::vector<StampedPose> poses;
  // A short stretch before the first node, at its rate: a sweep placed there
  // with an offset that has since moved earlier still deskews (first order,
  // residuals/time_offset.h; the offsets move by a few ms at most after the
  // initialisation).
  const int64_t kBefore = kExtrapolateBeforeFirstNodeNs;
  if (!nodes.empty()) {
    const ClockShift back{ImuRate{nodes[0].omega_I, s.V(0)}, 0.0};
    poses.push_back({nodes[0].t_ns - kBefore, back.At(s.NodePose(0), -NsToSeconds(kBefore))});
  }
  size_t j = 0;
  for (size_t k = 0; k < nodes.size(); ++k) {
    const int64_t t0 = nodes[k].t_ns;
    poses.push_back({t0, s.NodePose(k)});
    const int64_t t1 = k + 1 < nodes.size() ? nodes[k + 1].t_ns : imu.back().t_ns;
    NavState x{s.NodePose(k), s.V(k)};
    while (j + 1 < imu.size() && imu[j + 1].t_ns <= t0) ++j;
    ImuSample a = imu[j];
    if (a.t_ns < t0 && j + 1 < imu.size()) a = InterpolateImu(a, imu[j + 1], t0);
    for (size_t i = j + 1; i < imu.size() && imu[i].t_ns < t1; ++i) {
      if (imu[i].t_ns <= a.t_ns) continue;
      x = IntegrateImu(x, a, imu[i], s.G(), s.Bg(k), s.Ba(k));
      a = imu[i];
      poses.push_back({a.t_ns, x.T_W_I});
    }
  }
  return PoseTrajectory::Create(std::move(poses));
}

void ReferToPreviousSweep(Observations* obs) {
  int reference_node = obs->first_scan_node;
  Pose z_T_L1_Lref;  // the first sweep: identity, without error
  Mat6 reference_covariance = Mat6::Zero();
  for (ScanPoseObservation& m : obs->scans) {
    const RelativeScanPose rel = RelativeScanPoseBetween(z_T_L1_Lref, reference_covariance, m.T_Lref_Lk, m.covariance);
    z_T_L1_Lref = m.T_Lref_Lk;
    reference_covariance = m.covariance;
    m.reference_node = std::exchange(reference_node, m.node);
    m.T_Lref_Lk = rel.z_T_La_Lk;
    m.covariance = rel.covariance;
  }
}

StatusOr<Observations> Rematch(const CalibrationData& d, CalibrationMode mode, const State& s,
                               const std::vector<TrajectoryNode>& nodes, int first_scan_node,
                               const MeasurementModelOptions& mm, RematchMap map, int threads, bool progress_on) {
  auto traj = SmoothedTrajectory(s, nodes, *d.imu);
  if (!traj.ok()) return traj.status();
  Observations out;
  std::optional<ScanToMapMatcher> matcher;
  const Pose T_I_L = s.L();
  // The first sweep's IMU pose, L1's (the predictions' reference; none
  // when no sweep matched in the filter).
  const Pose T_W_I1 =
      first_scan_node >= 0 ? ScanShift(nodes[first_scan_node]).At(s.NodePose(first_scan_node), s.dt_I_L) : Pose();
  const bool trajectory_map =
      d.MatcherBase().kind == MatcherKind::kPointToPlane &&
      (map == RematchMap::kTrajectory || (map == RematchMap::kTrajectoryInJoint && mode == CalibrationMode::kJoint));
  // Sweeps by their LiDAR stamps onto the nodes the filter placed them at.
  std::map<int64_t, int> node_of_stamp;
  for (size_t k = 0; k < nodes.size(); ++k) {
    if (nodes[k].scan_stamp_ns >= 0) node_of_stamp[nodes[k].scan_stamp_ns] = static_cast<int>(k);
  }
  const int64_t dt_L = SecondsToNs(s.dt_I_L), dt_C = SecondsToNs(s.dt_I_C);
  struct Prepared {
    bool usable = false;
    int node = -1;
    int64_t stamp_ns = 0;      ///< the LiDAR's own
    Pose T_W_Ik;
    std::optional<ScanMatcherOptions> matcher;  ///< for its density: the first sweep's only (the matcher's)
    PointsL points;            ///< deskewed and filtered
    int partner = -1;          ///< the node of the next image (joint mode)
    bool has_plane = false;
    PlanePairObservation plane;
  };
  // `with_plane`: the board plane is found too (the trajectory map's second
  // pass has it from the first).
  auto prepare = [&](LidarScan& scan, bool with_plane, Prepared* p) {
    if (scan.points.empty()) return;
    auto it = node_of_stamp.find(scan.stamp_ns);
    if (it == node_of_stamp.end() || it->second < first_scan_node) return;
    p->node = it->second;
    p->stamp_ns = scan.stamp_ns;
    scan.stamp_ns += dt_L;  // deskewed into the frame at the current offset
    if (!DeskewScan(*traj, T_I_L, &scan).ok()) return;
    p->usable = true;
    p->T_W_Ik = ScanShift(nodes[p->node]).At(s.NodePose(p->node), s.dt_I_L);
    if (p->node == first_scan_node) p->matcher = MatcherOptionsFor(scan, d.MatcherBase());
    p->points = FilterScan(scan, d.scan_filter);
    if (mode != CalibrationMode::kJoint || !with_plane) return;
    for (size_t k = p->node + 1; k < nodes.size(); ++k) {
      if (nodes[k].frame >= 0) {
        p->partner = static_cast<int>(k);
        break;
      }
    }
    p->has_plane = p->partner >= 0 && FindSweepBoardPlane(d, mm, scan, p->T_W_Ik, T_I_L, dt_C, &p->plane);
  };
  auto consume = [&](const Prepared& p) {
    if (!p.usable) return;
    if (out.first_scan_node < 0 && p.node != first_scan_node) return;
    std::optional<Pose> predicted;
    if (out.first_scan_node >= 0) predicted = PredictedScanPose(T_W_I1, p.T_W_Ik, T_I_L);
    if (!matcher) matcher.emplace(*p.matcher);  // p is the first sweep's (above)
    const ScanMatch m = matcher->Add(p.stamp_ns, p.points, predicted);
    if (out.first_scan_node < 0) {
      if (!m.accepted) return;
      out.first_scan_node = p.node;
    } else if (m.accepted) {
      out.scans.push_back(
          {out.first_scan_node, p.node, m.T_L1_Lk, ScanCovariance(m.information, mm)});
    }
    if (!p.has_plane) return;
    PlanePairObservation pp = p.plane;
    pp.scan_node = p.node;
    pp.frame_node = p.partner;
    const CameraFrame& f = *d.frames[nodes[p.partner].frame];
    pp.plane_C = {f.n_C, f.d_C};
    pp.covariance_C = CameraPlaneNoise(f, d.board_extent ? &*d.board_extent : nullptr, mm);
    out.planes.push_back(pp);
  };
  // Prepares the sweeps a few per thread at a time (enough to keep the
  // threads busy, few enough to hold: an Ouster-128 sweep is about 3 MB)
  // and hands them on in time order.
  const size_t batch_size = 4 * static_cast<size_t>(std::max(1, threads));
  auto each_prepared = [&](const std::string& stage, bool with_plane,
                           const std::function<void(Prepared&)>& on_prepared) -> Status {
    std::vector<LidarScan> batch;
    auto run_batch = [&] {
      std::vector<Prepared> prepared(batch.size());
      const int n = static_cast<int>(batch.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(std::max(1, threads))
      for (int i = 0; i < n; ++i) prepare(batch[i], with_plane, &prepared[i]);
      for (Prepared& p : prepared) on_prepared(p);
      batch.clear();
    };
    LVICALIB_RETURN_IF_ERROR(d.ForEachSweep(stage, progress_on, [&](LidarScan&& scan) {
      batch.push_back(std::move(scan));
      if (batch.size() >= batch_size) run_batch();
    }));
    run_batch();
    return Status::Ok();
  };
  if (!trajectory_map) {
    LVICALIB_RETURN_IF_ERROR(each_prepared("re-matching sweeps", true, consume));
    return out;
  }
  // The trajectory's map, in two passes over the recording, so that no
  // sweep's points are held between them (issue 11's memory bound; the
  // second deskews and filters every sweep again, the same way).
  // Pass 1: the first sweep defines L1 and seeds the map, as in the
  // odometry; the keyframes after it, by the odometry's motion rule, go
  // into the map at their predicted poses; every sweep keeps its stamp,
  // node, pose and board plane, and drops its points.
  std::optional<ScanMatcherOptions> first_options;
  std::vector<Prepared> placed;  // after the first sweep, in time order, without points
  std::map<int64_t, size_t> placed_of_stamp;
  std::vector<Pose> T_L1_Lk;
  std::vector<char> keyframe;
  Pose last;  // the last keyframe's pose; the first sweep's is L1 itself
  LVICALIB_RETURN_IF_ERROR(each_prepared("placing the trajectory's map", true, [&](Prepared& p) {
    if (!p.usable) return;
    if (!first_options) {
      if (p.node != first_scan_node) return;
      first_options = *p.matcher;
      consume(p);
      return;
    }
    if (out.first_scan_node < 0) return;  // the first sweep did not match
    T_L1_Lk.push_back(PredictedScanPose(T_W_I1, p.T_W_Ik, T_I_L));
    const bool is_keyframe = PastKeyframe(*first_options, last, T_L1_Lk.back());
    keyframe.push_back(is_keyframe ? 1 : 0);
    if (is_keyframe) {
      last = T_L1_Lk.back();
      matcher->AddToMap(p.points, last);
    }
    p.points = PointsL();
    placed_of_stamp[p.stamp_ns] = placed.size();
    placed.push_back(std::move(p));
  }));
  if (out.first_scan_node < 0) return out;  // the caller keeps the previous observations
  matcher->FreezeMap();
  // Pass 2: each sweep against the others. A keyframe's own points leave
  // the map for its match, or the match would find its prediction by
  // construction. The sweeps come out of the same deskew and filter as in
  // pass 1, so removing a keyframe undoes its insertion exactly.
  LVICALIB_RETURN_IF_ERROR(each_prepared("re-matching sweeps", false, [&](Prepared& p) {
    const auto it = placed_of_stamp.find(p.stamp_ns);
    if (!p.usable || it == placed_of_stamp.end()) return;
    const size_t i = it->second;
    p.partner = placed[i].partner;
    p.has_plane = placed[i].has_plane;
    p.plane = placed[i].plane;
    if (keyframe[i]) matcher->RemoveFromMap(p.points, T_L1_Lk[i]);
    consume(p);
    if (keyframe[i]) matcher->AddToMap(p.points, T_L1_Lk[i]);
  }));
  return out;
}

}  // namespace lvicalib
