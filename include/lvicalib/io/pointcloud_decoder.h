// Decoding of sensor_msgs/PointCloud2 payloads (and PCL's PCLPointCloud2,
// which has the same layout) into lvicalib::LidarScan, by field name,
// datatype and offset: any point_step, any field order, either endianness.
//
// Per-point time conventions (DESIGN.md section 7):
//   driver            field          type     unit  base
//   Ouster            t              uint32   ns    relative to the stamp (scan start)
//   Velodyne (ROS)    time           float32  s     relative to the stamp
//   Hesai             timestamp      float64  s     absolute (same clock as the stamp)
//   Livox             offset_time    uint32   ns    relative to the stamp
//   Nebula / Autoware time_stamp     uint32   ns    relative to the stamp
// The firing time of a point is stored as dt_ns = t_point - stamp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

/// sensor_msgs/PointField datatypes (same values as in the message).
enum class PointFieldType : uint8_t {
  kInt8 = 1,
  kUint8 = 2,
  kInt16 = 3,
  kUint16 = 4,
  kInt32 = 5,
  kUint32 = 6,
  kFloat32 = 7,
  kFloat64 = 8,
};

/// Size in bytes of a datatype; 0 for a value outside 1..8.
int PointFieldTypeSize(uint8_t datatype);
/// "uint32", "float64", ... ("unknown(9)" for bad values).
std::string PointFieldTypeName(uint8_t datatype);

struct PointFieldDesc {
  std::string name;
  uint32_t offset = 0;
  uint8_t datatype = 0;
  uint32_t count = 1;
};

/// The layout part of a PointCloud2 message (everything but stamp and data).
struct CloudLayout {
  uint32_t width = 0;
  uint32_t height = 0;
  uint32_t point_step = 0;
  uint32_t row_step = 0;
  bool is_bigendian = false;
  std::vector<PointFieldDesc> fields;
  /// "x:float32@0 y:float32@4 ..." for messages.
  std::string Describe() const;
};

/// A cloud as recorded: layout plus the point bytes (row_step * height).
struct RawCloud {
  CloudLayout layout;
  std::vector<uint8_t> data;
};

enum class TimeUnit { kSeconds, kMilliseconds, kMicroseconds, kNanoseconds };
enum class TimeReference { kRelativeToStamp, kAbsolute };

/// Parses "s", "ms", "us", "ns" (case-insensitive) and "relative", "absolute".
StatusOr<TimeUnit> ParseTimeUnit(const std::string& text);
StatusOr<TimeReference> ParseTimeReference(const std::string& text);
std::string TimeUnitName(TimeUnit unit);
std::string TimeReferenceName(TimeReference reference);

/// How to read the per-point time. An empty name means auto-detection from
/// the known driver conventions above.
struct TimeFieldSpec {
  std::string name;
  TimeUnit unit = TimeUnit::kNanoseconds;
  TimeReference reference = TimeReference::kRelativeToStamp;
  bool IsAuto() const { return name.empty(); }
  /// "t (uint32? ns, relative)" style text for reports.
  std::string Describe() const;
};

/// Finds the time field among `fields` by the known conventions. Fails, with
/// the list of fields present, when none matches.
StatusOr<TimeFieldSpec> DetectTimeField(const std::vector<PointFieldDesc>& fields);

/// A decoder bound to one layout; build it once per layout and reuse it for
/// every message with that layout (MatchesLayout tells).
class PointCloudDecoder {
 public:
  /// Validates the layout: x, y, z present as float32/float64, fields inside
  /// point_step, point_step * width <= row_step; resolves the time field
  /// (auto-detected if `time_spec` is auto), intensity and ring (optional:
  /// "intensity" or "reflectivity"; "ring", "channel", "laser_id" or "line").
  static StatusOr<PointCloudDecoder> Create(const CloudLayout& layout,
                                            const TimeFieldSpec& time_spec);

  /// True when `layout` has the same fields, steps and endianness as the one
  /// this decoder was built for (width and height may differ).
  bool MatchesLayout(const CloudLayout& layout) const;

  /// Decodes `size` bytes of point data with the given width/height/row_step.
  /// NaN/Inf and all-zero points are dropped and counted, as are points whose
  /// time is more than 1 s away from the stamp. Fails when the buffer is
  /// shorter than the layout says.
  Status Decode(const uint8_t* data,
                size_t size,
                uint32_t width,
                uint32_t height,
                uint32_t row_step,
                int64_t stamp_ns,
                LidarScan* scan) const;

  const TimeFieldSpec& time_spec() const { return time_spec_; }
  uint8_t time_datatype() const { return time_.type; }
  bool has_ring() const { return ring_.type != 0; }
  bool has_intensity() const { return intensity_.type != 0; }
  const std::string& ring_field() const { return ring_name_; }

 private:
  struct Field {
    uint32_t offset = 0;
    uint8_t type = 0;  // 0: absent
  };
  PointCloudDecoder() = default;

  CloudLayout layout_;
  TimeFieldSpec time_spec_;
  std::string ring_name_;
  Field x_, y_, z_, intensity_, ring_, time_;
  bool swap_bytes_ = false;
  double time_scale_to_ns_ = 1.0;
};

/// One-shot decode of a raw cloud (builds a decoder for its layout).
StatusOr<LidarScan> DecodeCloud(const RawCloud& cloud,
                                const TimeFieldSpec& time_spec,
                                int64_t stamp_ns);

}  // namespace lvicalib
