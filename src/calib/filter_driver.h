// The filter's driver (internal to lvicalib_calib): steps the EKF through a
// recording in time order, images and sweeps as they come, and keeps what
// the batch starts from (nodes, observations) and the history.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "lvicalib/calib/extrinsic_filter_run.h"
#include "lvicalib/ekf/innovation_scale.h"

namespace lvicalib {

// Drives the EKF through the recording in time order.
class FilterDriver {
 public:
  FilterDriver(const CalibrationData& d, CalibrationMode mode, const FilterRunOptions& o, ExtrinsicEkf* ekf,
               size_t k, const ImuSample& start);

  // Offsets in use, ns: an image stamped t_C is processed at t_C + dt_I_C.
  int64_t DtC() const { return SecondsToNs(ekf_.dt_I_C()); }
  int64_t DtL() const { return SecondsToNs(ekf_.dt_I_L()); }
  int64_t FrameTime(const CameraFrame& f) const { return f.stamp_ns + DtC(); }

  int64_t end_ns() const { return imu_.back().t_ns; }

  /// Processes every image up to t_ns, then propagates to t_ns.
  void AdvanceTo(int64_t t_ns);

  /// Deskews, matches and (joint mode) searches the board plane of one sweep.
  void HandleScan(LidarScan&& scan, std::optional<ScanToMapMatcher>* matcher, FilterSolution* out);

  void Finish();

  std::vector<FilterHistoryRow> history;
  std::vector<TrajectoryNode> nodes;
  int first_scan_node = -1;
  std::vector<ScanPoseObservation> scan_poses;
  std::vector<PlanePairObservation> plane_pairs;
  std::map<std::string, int64_t> refused_;
  int64_t deskew_failed_ = 0;
  // Sweeps not used, by cause, and the span of all sweeps (IMU clock).
  int64_t empty_sweeps_ = 0, sweeps_before_start_ = 0, sweeps_past_end_ = 0;
  int64_t first_sweep_ns_ = INT64_MIN, last_sweep_ns_ = INT64_MIN;
  InnovationScale scan_noise{6, 0};  ///< FilterRunOptions::scan_noise_block, set by the constructor
  /// The filter's scan-pose noise model: the measurement model with
  /// FilterRunOptions::scan_covariance_scale and its floors.
  MeasurementModelOptions filter_scan_model_;

 private:
  void PropagateTo(int64_t t_ns);

  // The filter's poses over [from, to]: the recent past as filtered, the
  // future as predicted by the IMU from the current state.
  StatusOr<PoseTrajectory> SweepTrajectory(int64_t from_ns, int64_t to_ns) const;

  void HandleFrame(const CameraFrame& f);
  /// The 3-sigma (largest axis, m) of the board centre's predicted place in
  /// the sweep's L, from the filter's covariance of its pose and T_I_L. A
  /// sweep's board plane is searched only when it is within the search's
  /// margin (BoardPlaneOptions::margin_m): beyond, the region may hold
  /// another surface that passes the plane's checks (random rig 36: the
  /// first sweep searched, at 0.5-0.9 m 3-sigma, gave a plane 28 mm from
  /// the board's along its normal, and the next 29 plane pairs were gated).
  double BoardPrediction3Sigma(const Pose& T_W_I, const Pose& T_I_L) const;

  // The node at the filter's current time (one per distinct time); a
  // sweep's node keeps its LiDAR stamp.
  int AddNode(int64_t scan_stamp_ns = -1);

  void Record(bool force = false);

  const CalibrationData& d_;
  CalibrationMode mode_;
  const FilterRunOptions& o_;
  ExtrinsicEkf& ekf_;
  const std::vector<ImuSample>& imu_;
  size_t k_;          // imu_[k_] is the last sample at or before the filter's time
  ImuSample last_;    // the (possibly interpolated) sample at the filter's time
  int64_t t0_;
  size_t next_frame_ = 0;
  std::deque<StampedPose> recent_;
  PlanePairObservation pending_plane_;
};


}  // namespace lvicalib
