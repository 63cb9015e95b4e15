// The LiDAR topic of a recording decoded once and held in memory, so that
// the calibration's passes over the sweeps (two for the initialisation, the
// filter's, one per outer iteration of the batch) read and decode the bag
// only once.
//
// A sweep is held as it was decoded, in a compact form: per point its
// position in L (float, as decoded), its time from the stamp (ns) and its
// ring, 17 bytes instead of LidarPoint's 24. The intensity and the column
// are not kept (nothing in the estimation reads them; a served scan has
// them 0). Every other field of the scan (stamp, frame id, size of the
// source cloud, drop counts) is kept, so a pass served from memory sees the
// same scans, bit for bit in what it reads, as a pass over the recording.
//
// A topic larger than the store's budget is held in part: its first sweeps,
// up to the budget, come from memory and the rest from the recording, read
// from just after the last held sweep's stamp (the reader's index finds the
// chunks). A 120 s Ouster-128 topic (2.65 GB) in the default 1.4 GB then
// reads about half of its sweeps from the file at each pass, instead of all
// of them, and the peak memory stays at the budget.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lvicalib/io/sensor_source.h"

namespace lvicalib {

struct SweepStoreOptions {
  /// The most memory the held sweeps may take, bytes. When the topic does
  /// not fit, the sweeps that fit are held (the first ones) and the rest
  /// are read from the recording at every pass. 1.4 GB holds a 60 s Ouster-128
  /// recording at 10 Hz whole (599 sweeps of 131,072 points, 1.32 GB); the
  /// rest of a run took 0.45 GB more at 120 s (the camera's detections and
  /// the batch problem), so the peak stays under the 2 GB the project
  /// targets (1.5 GB gave 1.97-2.00 GB at 120 s). 0 turns the store off.
  int64_t max_bytes = 1'400'000'000;  // 1.4 GB, calibrate's --sweep-store-gb default
  bool progress = true;  ///< a progress line on a terminal while loading
};

/// A SensorSource that answers reads of one LiDAR topic from memory and
/// hands every other read to the source it wraps.
class SweepStoreSource : public SensorSource {
 public:
  /// Reads `topic` of `base` (with its per-point time `time`) once. A
  /// structural error of the read (missing topic, wrong type, no time
  /// field) is returned as the recording's reader gives it. When the sweeps
  /// do not all fit in `options.max_bytes`, the first ones are held and the
  /// rest are read from `base` (complete() is false); when not even the
  /// first fits, every read goes to `base` (held() is false).
  static StatusOr<std::unique_ptr<SweepStoreSource>> Load(SensorSource* base, const std::string& topic,
                                                          const TimeFieldSpec& time,
                                                          const SweepStoreOptions& options);

  const std::string& path() const override { return base_->path(); }
  std::vector<TopicInfo> Topics() const override { return base_->Topics(); }
  /// A request for only the held topic, with the same time field, is
  /// answered from memory (sweeps stamped after request.end_ns are not
  /// delivered); `report` then gets the load's statistics for the topic,
  /// with `delivered` counting what this read handed over. Sweeps after
  /// the held ones are read from the recording in the same call.
  Status Read(const StreamRequest& request, const StreamHandlers& handlers, StreamReport* report) override;

  /// At least one sweep is in memory.
  bool held() const { return held_; }
  /// Every sweep of the topic is in memory.
  bool complete() const { return held_ && sweeps_.size() == stamps_.size(); }
  int64_t sweeps() const { return static_cast<int64_t>(sweeps_.size()); }
  int64_t bytes() const { return bytes_; }
  /// header.frame_id of the topic's first sweep ("" if none).
  std::string frame_id() const;
  /// "412 sweeps, 53.1 M points, 0.90 GB in memory", with how many are read
  /// from the recording and why when not all are held.
  std::string Describe() const;

 private:
  /// A sweep's arrays live in the store's arena (below).
  struct Sweep {
    int64_t stamp_ns = 0;
    std::string frame_id;
    uint32_t width = 0, height = 0;
    ScanDropCounts dropped;
    size_t points = 0;
    const float* xyz = nullptr;        ///< 3 per point
    const int32_t* dt_ns = nullptr;    ///< 1 per point
    const uint8_t* ring8 = nullptr;    ///< 1 per point when every ring < 256
    const uint16_t* ring16 = nullptr;  ///< else 1 per point
  };
  class Arena;
  SweepStoreSource(SensorSource* base, std::string topic, TimeFieldSpec time)
      : base_(base), topic_(std::move(topic)), time_(std::move(time)) {}
  bool Serves(const StreamRequest& r) const;
  bool Hold(LidarScan&& scan);  // false: no memory for it
  LidarScan Unpack(const Sweep& s) const;

  SensorSource* base_;
  std::string topic_;
  TimeFieldSpec time_;
  bool held_ = false;
  std::vector<int64_t> stamps_;  // of every sweep the load's read delivered, held or not
  std::string not_held_reason_;  // why not all are held
  std::vector<Sweep> sweeps_;
  std::shared_ptr<Arena> arena_;  // shared_ptr: the type is complete only in the .cc
  int64_t bytes_ = 0, points_ = 0;
  StreamReport load_report_;
};

}  // namespace lvicalib
