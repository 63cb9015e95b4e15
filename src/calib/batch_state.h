// The batch problem's state and observations (internal to lvicalib_calib):
// one parameter block per node and the shared blocks, the scan poses and
// plane pairs placed on the nodes, and how a node's pose moves with a clock
// offset.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "factors/right_quaternion_manifold.h"
#include "lvicalib/calib/calibration_data.h"
#include "lvicalib/residuals/time_offset.h"

namespace lvicalib {

using Vec9 = Eigen::Matrix<double, 9, 1>;

struct Observations {
  int first_scan_node = -1;
  std::vector<ScanPoseObservation> scans;
  std::vector<PlanePairObservation> planes;
};

// The state of the problem: one block per node and the shared blocks.
struct State {
  std::vector<std::array<double, 7>> pose;
  std::vector<std::array<double, 9>> vb;
  std::array<double, 7> T_I_C, T_I_L;
  std::array<double, 3> g;
  double dt_I_C = 0, dt_I_L = 0;  // s, t_I = t_S + dt_I_S
  /// The map's drift at each scan pose of the Observations (BatchOptions::
  /// scan_pose_drift; empty without it), in the tangent of its residual.
  std::vector<std::array<double, 6>> drift;

  void From(const std::vector<TrajectoryNode>& nodes, const Pose& C, const Pose& L, const Vec3& g_W, double dt_C,
            double dt_L) {
    dt_I_C = dt_C;
    dt_I_L = dt_L;
    pose.resize(nodes.size());
    vb.resize(nodes.size());
    for (size_t k = 0; k < nodes.size(); ++k) {
      PoseToBlock(nodes[k].T_W_I, pose[k].data());
      Eigen::Map<Vec9> v(vb[k].data());
      v << nodes[k].v_W, nodes[k].b_g, nodes[k].b_a;
    }
    PoseToBlock(C, T_I_C.data());
    PoseToBlock(L, T_I_L.data());
    Eigen::Map<Vec3>{g.data()} = g_W;
  }
  Pose NodePose(size_t k) const { return PoseFromBlock(pose[k].data()); }
  Vec3 V(size_t k) const { return Eigen::Map<const Vec3>(vb[k].data()); }
  Vec3 Bg(size_t k) const { return Eigen::Map<const Vec3>(vb[k].data() + 3); }
  Vec3 Ba(size_t k) const { return Eigen::Map<const Vec3>(vb[k].data() + 6); }
  Pose C() const { return PoseFromBlock(T_I_C.data()); }
  Pose L() const { return PoseFromBlock(T_I_L.data()); }
  Vec3 G() const { return Eigen::Map<const Vec3>(g.data()); }
};

// How a node's pose moves with a clock offset (residuals/time_offset.h):
// it was placed at the sensor's stamp plus dt0 = t_ns - stamp.
inline ClockShift ShiftOf(const TrajectoryNode& n, int64_t stamp_ns) {
  return ClockShift{ImuRate{n.omega_I, n.v_W}, NsToSeconds(n.t_ns - stamp_ns)};
}
inline ClockShift FrameShift(const CalibrationData& d, const TrajectoryNode& n) {
  return ShiftOf(n, d.frames[n.frame]->stamp_ns);
}
inline ClockShift ScanShift(const TrajectoryNode& n) { return ShiftOf(n, n.scan_stamp_ns >= 0 ? n.scan_stamp_ns : n.t_ns); }

}  // namespace lvicalib
