#include "lvicalib/io/pointcloud_decoder.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <sstream>

#include "lvicalib/time.h"

namespace lvicalib {
namespace {

/// A point whose firing time is further than this from the scan stamp is not
/// part of the scan (a 10 Hz sweep spans 0.1 s; 1 s leaves room for 1 Hz).
constexpr int64_t kMaxPointTimeFromStampNs = kNsPerSecond;

constexpr bool kHostIsBigEndian =
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    true;
#else
    false;
#endif

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

template <typename T>
inline T Load(const uint8_t* p, bool swap) {
  T v;
  if (!swap) {
    std::memcpy(&v, p, sizeof(T));
    return v;
  }
  uint8_t b[sizeof(T)];
  for (size_t i = 0; i < sizeof(T); ++i) {
    b[i] = p[sizeof(T) - 1 - i];
  }
  std::memcpy(&v, b, sizeof(T));
  return v;
}

/// Reads a field of any PointField type as Out (a float as double; an
/// integer exactly as int64 for nanosecond times).
template <typename Out>
inline Out LoadAs(const uint8_t* p, uint8_t type, bool swap) {
  switch (static_cast<PointFieldType>(type)) {
    case PointFieldType::kInt8:
      return static_cast<Out>(static_cast<int8_t>(*p));
    case PointFieldType::kUint8:
      return static_cast<Out>(*p);
    case PointFieldType::kInt16:
      return static_cast<Out>(Load<int16_t>(p, swap));
    case PointFieldType::kUint16:
      return static_cast<Out>(Load<uint16_t>(p, swap));
    case PointFieldType::kInt32:
      return static_cast<Out>(Load<int32_t>(p, swap));
    case PointFieldType::kUint32:
      return static_cast<Out>(Load<uint32_t>(p, swap));
    case PointFieldType::kFloat32:
      return static_cast<Out>(Load<float>(p, swap));
    case PointFieldType::kFloat64:
      return static_cast<Out>(Load<double>(p, swap));
  }
  return Out(0);
}
inline double LoadAsDouble(const uint8_t* p, uint8_t type, bool swap) { return LoadAs<double>(p, type, swap); }
inline int64_t LoadAsInt64(const uint8_t* p, uint8_t type, bool swap) { return LoadAs<int64_t>(p, type, swap); }

bool IsFloatType(uint8_t type) {
  return type == static_cast<uint8_t>(PointFieldType::kFloat32) ||
         type == static_cast<uint8_t>(PointFieldType::kFloat64);
}

const PointFieldDesc* FindField(const std::vector<PointFieldDesc>& fields,
                                std::initializer_list<const char*> names) {
  for (const char* name : names) {
    for (const auto& f : fields) {
      if (f.name == name) {
        return &f;
      }
    }
  }
  return nullptr;
}

std::string FieldNames(const std::vector<PointFieldDesc>& fields) {
  std::string out;
  for (const auto& f : fields) {
    out += (out.empty() ? "" : ", ") + f.name + " (" + PointFieldTypeName(f.datatype) + ")";
  }
  return out.empty() ? "none" : out;
}

double NsPerUnit(TimeUnit unit) {
  switch (unit) {
    case TimeUnit::kSeconds:
      return 1e9;
    case TimeUnit::kMilliseconds:
      return 1e6;
    case TimeUnit::kMicroseconds:
      return 1e3;
    case TimeUnit::kNanoseconds:
      return 1.0;
  }
  return 1.0;
}

}  // namespace

int PointFieldTypeSize(uint8_t datatype) {
  switch (datatype) {
    case 1:
    case 2:
      return 1;
    case 3:
    case 4:
      return 2;
    case 5:
    case 6:
    case 7:
      return 4;
    case 8:
      return 8;
    default:
      return 0;
  }
}

std::string PointFieldTypeName(uint8_t datatype) {
  static const char* kNames[] = {
      "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
  if (datatype >= 1 && datatype <= 8) {
    return kNames[datatype - 1];
  }
  return "unknown(" + std::to_string(datatype) + ")";
}

std::string CloudLayout::Describe() const {
  std::ostringstream os;
  os << width << "x" << height << ", point_step " << point_step << ", row_step " << row_step
     << (is_bigendian ? ", big-endian" : "") << ", fields:";
  for (const auto& f : fields) {
    os << " " << f.name << ":" << PointFieldTypeName(f.datatype) << "@" << f.offset;
    if (f.count != 1) {
      os << "x" << f.count;
    }
  }
  return os.str();
}

StatusOr<TimeUnit> ParseTimeUnit(const std::string& text) {
  const std::string t = Lower(text);
  if (t == "s" || t == "sec" || t == "seconds") return TimeUnit::kSeconds;
  if (t == "ms" || t == "milliseconds") return TimeUnit::kMilliseconds;
  if (t == "us" || t == "microseconds") return TimeUnit::kMicroseconds;
  if (t == "ns" || t == "nanoseconds") return TimeUnit::kNanoseconds;
  return Status::Error("time unit should be one of s, ms, us, ns, but got '" + text + "'");
}

StatusOr<TimeReference> ParseTimeReference(const std::string& text) {
  const std::string t = Lower(text);
  if (t == "relative") return TimeReference::kRelativeToStamp;
  if (t == "absolute") return TimeReference::kAbsolute;
  return Status::Error("time base should be 'relative' or 'absolute', but got '" + text + "'");
}

std::string TimeUnitName(TimeUnit unit) {
  switch (unit) {
    case TimeUnit::kSeconds:
      return "s";
    case TimeUnit::kMilliseconds:
      return "ms";
    case TimeUnit::kMicroseconds:
      return "us";
    case TimeUnit::kNanoseconds:
      return "ns";
  }
  return "?";
}

std::string TimeReferenceName(TimeReference reference) {
  return reference == TimeReference::kAbsolute ? "absolute" : "relative";
}

std::string TimeFieldSpec::Describe() const {
  if (IsAuto()) {
    return "auto";
  }
  return "'" + name + "' in " + TimeUnitName(unit) + ", " + TimeReferenceName(reference) +
         (reference == TimeReference::kRelativeToStamp ? " to the stamp" : "");
}

StatusOr<TimeFieldSpec> DetectTimeField(const std::vector<PointFieldDesc>& fields) {
  struct Convention {
    const char* name;
    bool is_float;  // the convention's expected storage class
    TimeUnit unit;
    TimeReference reference;
  };
  // Order matters only when a cloud carries several of these.
  static const Convention kConventions[] = {
      {"t", false, TimeUnit::kNanoseconds, TimeReference::kRelativeToStamp},            // Ouster
      {"time", true, TimeUnit::kSeconds, TimeReference::kRelativeToStamp},              // Velodyne
      {"offset_time", false, TimeUnit::kNanoseconds, TimeReference::kRelativeToStamp},  // Livox
      {"time_stamp", false, TimeUnit::kNanoseconds, TimeReference::kRelativeToStamp},   // Nebula
      {"timestamp", true, TimeUnit::kSeconds, TimeReference::kAbsolute},                // Hesai
  };
  for (const auto& c : kConventions) {
    const PointFieldDesc* f = FindField(fields, {c.name});
    if (f == nullptr) {
      continue;
    }
    TimeFieldSpec spec;
    spec.name = c.name;
    spec.unit = c.unit;
    spec.reference = c.reference;
    const bool is_float = IsFloatType(f->datatype);
    if (is_float != c.is_float) {
      // Same name, other storage: the usual variants are integer nanoseconds
      // and float seconds. A uint64 does not exist in PointField.
      spec.unit = is_float ? TimeUnit::kSeconds : TimeUnit::kNanoseconds;
    }
    return spec;
  }
  return Status::Error(
      "no per-point time field found (known: t, time, offset_time, time_stamp, timestamp); "
      "fields present: " +
      FieldNames(fields) + ". Configure lidar.time_field {name, unit, base} in the rig YAML");
}

StatusOr<PointCloudDecoder> PointCloudDecoder::Create(const CloudLayout& layout,
                                                      const TimeFieldSpec& time_spec) {
  PointCloudDecoder d;
  d.layout_ = layout;
  d.swap_bytes_ = layout.is_bigendian != kHostIsBigEndian;
  if (layout.point_step == 0) {
    return Status::Error("point_step is 0");
  }
  for (const auto& f : layout.fields) {
    const int size = PointFieldTypeSize(f.datatype);
    if (size == 0) {
      return Status::Error("field '" + f.name + "' has invalid datatype " +
                           std::to_string(f.datatype));
    }
    if (static_cast<uint64_t>(f.offset) + static_cast<uint64_t>(size) * std::max(1u, f.count) >
        layout.point_step) {
      return Status::Error("field '" + f.name + "' at offset " + std::to_string(f.offset) +
                           " runs past point_step " + std::to_string(layout.point_step));
    }
  }
  // Two fields with one name, or two fields sharing bytes, leave it open
  // which value a point has: a writer bug that must not be decoded silently.
  for (size_t i = 0; i < layout.fields.size(); ++i) {
    const PointFieldDesc& a = layout.fields[i];
    const uint64_t a_end =
        a.offset + static_cast<uint64_t>(PointFieldTypeSize(a.datatype)) * std::max(1u, a.count);
    for (size_t j = i + 1; j < layout.fields.size(); ++j) {
      const PointFieldDesc& b = layout.fields[j];
      // PCL names its padding fields "_", several to a layout.
      if (a.name == b.name && a.name != "_") {
        return Status::Error("field '" + a.name + "' is listed twice (offsets " +
                             std::to_string(a.offset) + " and " + std::to_string(b.offset) + ")");
      }
      const uint64_t b_end =
          b.offset + static_cast<uint64_t>(PointFieldTypeSize(b.datatype)) * std::max(1u, b.count);
      if (a.offset < b_end && b.offset < a_end) {
        return Status::Error("fields '" + a.name + "' (bytes " + std::to_string(a.offset) + "-" +
                             std::to_string(a_end - 1) + ") and '" + b.name + "' (bytes " +
                             std::to_string(b.offset) + "-" + std::to_string(b_end - 1) +
                             ") overlap");
      }
    }
  }
  auto bind_xyz = [&](const char* name, Field* out) -> Status {
    const PointFieldDesc* f = FindField(layout.fields, {name});
    if (f == nullptr) {
      return Status::Error(std::string("no '") + name +
                           "' field; fields present: " + FieldNames(layout.fields));
    }
    if (!IsFloatType(f->datatype)) {
      return Status::Error(std::string("field '") + name + "' should be float32 or float64, but is " +
                           PointFieldTypeName(f->datatype));
    }
    *out = Field{f->offset, f->datatype};
    return Status::Ok();
  };
  LVICALIB_RETURN_IF_ERROR(bind_xyz("x", &d.x_));
  LVICALIB_RETURN_IF_ERROR(bind_xyz("y", &d.y_));
  LVICALIB_RETURN_IF_ERROR(bind_xyz("z", &d.z_));

  if (const PointFieldDesc* f = FindField(layout.fields, {"intensity", "reflectivity"})) {
    d.intensity_ = Field{f->offset, f->datatype};
  }
  if (const PointFieldDesc* f = FindField(layout.fields, {"ring", "channel", "laser_id", "line"})) {
    if (IsFloatType(f->datatype)) {
      return Status::Error("ring field '" + f->name + "' should be an integer, but is " +
                           PointFieldTypeName(f->datatype));
    }
    d.ring_ = Field{f->offset, f->datatype};
    d.ring_name_ = f->name;
  }

  if (time_spec.IsAuto()) {
    auto detected = DetectTimeField(layout.fields);
    if (!detected.ok()) {
      return detected.status();
    }
    d.time_spec_ = *detected;
  } else {
    d.time_spec_ = time_spec;
  }
  const PointFieldDesc* tf = FindField(layout.fields, {d.time_spec_.name.c_str()});
  if (tf == nullptr) {
    return Status::Error("configured time field '" + d.time_spec_.name +
                         "' is not in the cloud; fields present: " + FieldNames(layout.fields));
  }
  d.time_ = Field{tf->offset, tf->datatype};
  d.time_scale_to_ns_ = NsPerUnit(d.time_spec_.unit);
  return d;
}

bool PointCloudDecoder::MatchesLayout(const CloudLayout& layout) const {
  if (layout.point_step != layout_.point_step || layout.is_bigendian != layout_.is_bigendian ||
      layout.fields.size() != layout_.fields.size()) {
    return false;
  }
  for (size_t i = 0; i < layout.fields.size(); ++i) {
    const auto& a = layout.fields[i];
    const auto& b = layout_.fields[i];
    if (a.name != b.name || a.offset != b.offset || a.datatype != b.datatype ||
        a.count != b.count) {
      return false;
    }
  }
  return true;
}

Status PointCloudDecoder::Decode(const uint8_t* data,
                                 size_t size,
                                 uint32_t width,
                                 uint32_t height,
                                 uint32_t row_step,
                                 int64_t stamp_ns,
                                 LidarScan* scan) const {
  const uint64_t step = layout_.point_step;
  if (static_cast<uint64_t>(width) * step > row_step) {
    return Status::Error("row_step " + std::to_string(row_step) + " is smaller than width " +
                         std::to_string(width) + " x point_step " + std::to_string(step));
  }
  const uint64_t needed = static_cast<uint64_t>(row_step) * height;
  if (size < needed) {
    return Status::Error("data holds " + std::to_string(size) + " bytes, but " +
                         std::to_string(height) + " rows x row_step " + std::to_string(row_step) +
                         " need " + std::to_string(needed));
  }
  scan->stamp_ns = stamp_ns;
  scan->width = width;
  scan->height = height;
  scan->points.clear();
  scan->dropped = ScanDropCounts{};
  // A cloud of no points: with width 0 the checks above hold for any
  // height, and walking 4e9 empty rows took the ros2_message_fuzzer past
  // its timeout (tests/data/fuzz_regressions/ros2_message_fuzzer/).
  if (width == 0 || height == 0) return Status::Ok();
  scan->points.reserve(static_cast<size_t>(width) * height);

  const bool swap = swap_bytes_;
  const bool xyz_f32 = x_.type == 7 && y_.type == 7 && z_.type == 7;
  const bool time_is_float = IsFloatType(time_.type);
  const bool absolute = time_spec_.reference == TimeReference::kAbsolute;
  // For absolute float times: subtract the whole seconds first (exact by
  // Sterbenz' lemma when the point time is near the stamp), then the fraction.
  const int64_t stamp_whole_s = stamp_ns / kNsPerSecond;
  const double stamp_whole_s_in_unit =
      static_cast<double>(stamp_whole_s) * (1e9 / time_scale_to_ns_);
  const int64_t stamp_frac_ns = stamp_ns - stamp_whole_s * kNsPerSecond;
  const bool organized = height > 1;

  for (uint32_t row = 0; row < height; ++row) {
    const uint8_t* row_ptr = data + static_cast<uint64_t>(row) * row_step;
    for (uint32_t col = 0; col < width; ++col) {
      const uint8_t* p = row_ptr + static_cast<uint64_t>(col) * step;
      float x, y, z;
      if (xyz_f32) {
        x = Load<float>(p + x_.offset, swap);
        y = Load<float>(p + y_.offset, swap);
        z = Load<float>(p + z_.offset, swap);
      } else {
        x = static_cast<float>(LoadAsDouble(p + x_.offset, x_.type, swap));
        y = static_cast<float>(LoadAsDouble(p + y_.offset, y_.type, swap));
        z = static_cast<float>(LoadAsDouble(p + z_.offset, z_.type, swap));
      }
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        ++scan->dropped.non_finite;
        continue;
      }
      if (x == 0.0f && y == 0.0f && z == 0.0f) {
        ++scan->dropped.zero_range;
        continue;
      }
      int64_t dt_ns;
      if (time_is_float) {
        const double v = LoadAsDouble(p + time_.offset, time_.type, swap);
        const double rel_in_unit = absolute ? (v - stamp_whole_s_in_unit) : v;
        const double rel_ns =
            rel_in_unit * time_scale_to_ns_ - (absolute ? static_cast<double>(stamp_frac_ns) : 0.0);
        if (!(std::abs(rel_ns) <= static_cast<double>(kMaxPointTimeFromStampNs))) {
          ++scan->dropped.time_out_of_scan;
          continue;
        }
        dt_ns = std::llround(rel_ns);
      } else {
        const int64_t v = LoadAsInt64(p + time_.offset, time_.type, swap);
        // Scaled and compared in double first: a time whose nanoseconds do
        // not fit int64, or an absolute time far from the stamp, is out of
        // the scan (and the integer arithmetic below stays defined).
        const double in_ns_d = static_cast<double>(v) * time_scale_to_ns_;
        const double dt_d = absolute ? in_ns_d - static_cast<double>(stamp_ns) : in_ns_d;
        if (!(std::abs(dt_d) <= 2.0 * kMaxPointTimeFromStampNs)) {
          ++scan->dropped.time_out_of_scan;
          continue;
        }
        const int64_t in_ns = time_scale_to_ns_ == 1.0 ? v : static_cast<int64_t>(in_ns_d);
        dt_ns = absolute ? in_ns - stamp_ns : in_ns;
        if (dt_ns > kMaxPointTimeFromStampNs || dt_ns < -kMaxPointTimeFromStampNs) {
          ++scan->dropped.time_out_of_scan;
          continue;
        }
      }
      LidarPoint& out = scan->points.emplace_back();
      out.p_L = Eigen::Vector3f(x, y, z);
      out.dt_ns = static_cast<int32_t>(dt_ns);
      if (intensity_.type != 0) {
        out.intensity =
            static_cast<float>(LoadAsDouble(p + intensity_.offset, intensity_.type, swap));
      }
      if (ring_.type != 0) {
        out.ring = static_cast<uint16_t>(LoadAsInt64(p + ring_.offset, ring_.type, swap));
      } else if (organized) {
        out.ring = static_cast<uint16_t>(row);
      }
      out.column = organized ? static_cast<uint16_t>(col) : 0;
    }
  }
  return Status::Ok();
}

StatusOr<LidarScan> DecodeCloud(const RawCloud& cloud,
                                const TimeFieldSpec& time_spec,
                                int64_t stamp_ns) {
  auto decoder = PointCloudDecoder::Create(cloud.layout, time_spec);
  if (!decoder.ok()) {
    return decoder.status();
  }
  LidarScan scan;
  LVICALIB_RETURN_IF_ERROR(decoder->Decode(cloud.data.data(),
                                           cloud.data.size(),
                                           cloud.layout.width,
                                           cloud.layout.height,
                                           cloud.layout.row_step,
                                           stamp_ns,
                                           &scan));
  return scan;
}

}  // namespace lvicalib
