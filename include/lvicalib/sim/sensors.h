// The simulated sensors. Every output is a pure function of the scenario,
// the seed and the frame index, so frames can be generated in any order and
// in parallel and the bag stays byte-identical for a seed.
//
// Time: t (double seconds) runs from the first IMU sample, at stamp T0 =
// scenario.start_time_s on the IMU clock. Sensor stamps carry their clock
// offsets: a camera frame exposed at IMU time t_I is stamped t_I - dt_I_C.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "lvicalib/sensor_data.h"
#include "lvicalib/sim/rig_motion.h"
#include "lvicalib/sim/scene.h"

namespace lvicalib::sim {

/// Deterministic seed of one frame of one stream.
uint64_t FrameSeed(uint64_t seed, uint64_t stream, uint64_t index);

/// When each sensor fires.
struct Timeline {
  explicit Timeline(const Scenario& s);
  int64_t t0_ns;          ///< stamp of IMU sample 0
  int imu_samples;        ///< covering [0, duration]
  double imu_period_s;
  int scans;              ///< complete sweeps inside [0, duration]
  double scan_period_s;
  double first_scan_s;    ///< start of sweep 0
  int images;
  double image_period_s;
  double first_image_s;
  double ImuTime(int k) const { return k * imu_period_s; }
  double ScanStart(int k) const { return first_scan_s + k * scan_period_s; }
  double ImageTime(int j) const { return first_image_s + j * image_period_s; }
  int64_t StampNs(double t_s, double clock_offset_s) const;
};

/// One sweep: points in L at their own firing times (ring = beam index,
/// beam 0 the highest, column = firing order) and what each point hit.
struct SimScan {
  LidarScan scan;
  std::vector<SurfaceKind> hit;  ///< per point
  double start_s = 0;            ///< IMU-clock time of column 0
};

SimScan SimulateLidarScan(const Scenario& s, const Timeline& tl, const RigMotion& motion,
                          const Scene& scene, int k);

/// The IMU stream, generated in order (biases are random walks).
class ImuSimulator {
 public:
  ImuSimulator(const Scenario& s, const Timeline& tl, const RigMotion& motion);
  /// Sample k (call with k = 0, 1, 2, ... in order). The true state and the
  /// biases used for it are returned through the optional pointers.
  ImuSample Next(RigState* truth = nullptr, Vec3* b_g = nullptr, Vec3* b_a = nullptr);

 private:
  const Scenario& s_;
  const Timeline& tl_;
  const RigMotion& motion_;
  Vec3 g_W_;
  Vec3 b_g_, b_a_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  int k_ = 0;
};

}  // namespace lvicalib::sim
