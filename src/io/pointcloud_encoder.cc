#include "lvicalib/io/pointcloud_encoder.h"

#include <cstring>

#include "lvicalib/time.h"

namespace lvicalib {
namespace {

enum class Role { kX, kY, kZ, kIntensity, kRing, kTime, kZero };

struct FieldSpec {
  const char* name;
  uint32_t offset;
  PointFieldType type;
  Role role;
};

struct DriverSpec {
  LidarDriverLayout layout;
  const char* name;
  uint32_t point_step;
  std::vector<FieldSpec> fields;
  TimeUnit time_unit;
  TimeReference time_reference;
};

const std::vector<DriverSpec>& Drivers() {
  using T = PointFieldType;
  static const std::vector<DriverSpec> kDrivers = {
      {LidarDriverLayout::kOuster,
       "ouster",
       48,
       {{"x", 0, T::kFloat32, Role::kX},
        {"y", 4, T::kFloat32, Role::kY},
        {"z", 8, T::kFloat32, Role::kZ},
        {"intensity", 16, T::kFloat32, Role::kIntensity},
        {"t", 20, T::kUint32, Role::kTime},
        {"reflectivity", 24, T::kUint16, Role::kZero},
        {"ring", 26, T::kUint16, Role::kRing},
        {"ambient", 28, T::kUint16, Role::kZero},
        {"range", 32, T::kUint32, Role::kZero}},
       TimeUnit::kNanoseconds,
       TimeReference::kRelativeToStamp},
      {LidarDriverLayout::kVelodyne,
       "velodyne",
       32,
       {{"x", 0, T::kFloat32, Role::kX},
        {"y", 4, T::kFloat32, Role::kY},
        {"z", 8, T::kFloat32, Role::kZ},
        {"intensity", 16, T::kFloat32, Role::kIntensity},
        {"ring", 20, T::kUint16, Role::kRing},
        {"time", 24, T::kFloat32, Role::kTime}},
       TimeUnit::kSeconds,
       TimeReference::kRelativeToStamp},
      {LidarDriverLayout::kHesai,
       "hesai",
       48,
       {{"x", 0, T::kFloat32, Role::kX},
        {"y", 4, T::kFloat32, Role::kY},
        {"z", 8, T::kFloat32, Role::kZ},
        {"intensity", 16, T::kFloat32, Role::kIntensity},
        {"timestamp", 24, T::kFloat64, Role::kTime},
        {"ring", 32, T::kUint16, Role::kRing}},
       TimeUnit::kSeconds,
       TimeReference::kAbsolute},
      {LidarDriverLayout::kLivox,
       "livox",
       24,
       {{"x", 0, T::kFloat32, Role::kX},
        {"y", 4, T::kFloat32, Role::kY},
        {"z", 8, T::kFloat32, Role::kZ},
        {"intensity", 12, T::kFloat32, Role::kIntensity},
        {"tag", 16, T::kUint8, Role::kZero},
        {"line", 17, T::kUint8, Role::kRing},
        {"offset_time", 20, T::kUint32, Role::kTime}},
       TimeUnit::kNanoseconds,
       TimeReference::kRelativeToStamp},
  };
  return kDrivers;
}

const DriverSpec& Spec(LidarDriverLayout layout) {
  for (const auto& d : Drivers()) {
    if (d.layout == layout) {
      return d;
    }
  }
  LOG(FATAL) << "unknown driver layout";
  return Drivers().front();
}

template <typename T>
void Store(uint8_t* dst, T value, bool swap) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (swap) {
    for (size_t i = 0; i < sizeof(T) / 2; ++i) {
      std::swap(b[i], b[sizeof(T) - 1 - i]);
    }
  }
  std::memcpy(dst, b, sizeof(T));
}

void StoreAs(uint8_t* dst, PointFieldType type, double value, bool swap) {
  switch (type) {
    case PointFieldType::kInt8:
      Store<int8_t>(dst, static_cast<int8_t>(value), swap);
      break;
    case PointFieldType::kUint8:
      Store<uint8_t>(dst, static_cast<uint8_t>(value), swap);
      break;
    case PointFieldType::kInt16:
      Store<int16_t>(dst, static_cast<int16_t>(value), swap);
      break;
    case PointFieldType::kUint16:
      Store<uint16_t>(dst, static_cast<uint16_t>(value), swap);
      break;
    case PointFieldType::kInt32:
      Store<int32_t>(dst, static_cast<int32_t>(value), swap);
      break;
    case PointFieldType::kUint32:
      Store<uint32_t>(dst, static_cast<uint32_t>(value), swap);
      break;
    case PointFieldType::kFloat32:
      Store<float>(dst, static_cast<float>(value), swap);
      break;
    case PointFieldType::kFloat64:
      Store<double>(dst, value, swap);
      break;
  }
}

}  // namespace

StatusOr<LidarDriverLayout> ParseLidarDriverLayout(const std::string& name) {
  std::string known;
  for (const auto& d : Drivers()) {
    if (name == d.name) {
      return d.layout;
    }
    known += (known.empty() ? "" : ", ") + std::string(d.name);
  }
  return Status::Error("unknown LiDAR point layout '" + name + "' (known: " + known + ")");
}

std::string LidarDriverLayoutName(LidarDriverLayout layout) { return Spec(layout).name; }

StatusOr<RawCloud> EncodeCloud(LidarDriverLayout driver,
                                   const LidarScan& scan,
                                   bool organized,
                                   bool big_endian) {
  const DriverSpec& spec = Spec(driver);
  const bool host_big = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;
  const bool swap = big_endian != host_big;
  RawCloud out;
  CloudLayout& layout = out.layout;
  layout.point_step = spec.point_step;
  layout.is_bigendian = big_endian;
  for (const auto& f : spec.fields) {
    layout.fields.push_back(PointFieldDesc{f.name, f.offset, static_cast<uint8_t>(f.type), 1});
  }
  if (organized) {
    if (scan.width == 0 || scan.height == 0) {
      return Status::Error("an organized cloud needs the scan's width and height");
    }
    layout.width = scan.width;
    layout.height = scan.height;
  } else {
    layout.width = static_cast<uint32_t>(scan.points.size());
    layout.height = 1;
  }
  layout.row_step = layout.width * layout.point_step;
  out.data.assign(static_cast<size_t>(layout.row_step) * layout.height, 0);

  const double ns_per_unit = spec.time_unit == TimeUnit::kSeconds ? 1e9 : 1.0;
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const LidarPoint& p = scan.points[i];
    size_t cell = i;
    if (organized) {
      if (p.ring >= layout.height || p.column >= layout.width) {
        return Status::Error("point " + std::to_string(i) + " at ring " + std::to_string(p.ring) +
                             ", column " + std::to_string(p.column) + " is outside the " +
                             std::to_string(layout.height) + "x" + std::to_string(layout.width) +
                             " grid");
      }
      cell = static_cast<size_t>(p.ring) * layout.width + p.column;
    }
    uint8_t* dst = out.data.data() + cell * layout.point_step;
    for (const auto& f : spec.fields) {
      double v = 0.0;
      switch (f.role) {
        case Role::kX:
          v = p.p_L.x();
          break;
        case Role::kY:
          v = p.p_L.y();
          break;
        case Role::kZ:
          v = p.p_L.z();
          break;
        case Role::kIntensity:
          v = p.intensity;
          break;
        case Role::kRing:
          v = p.ring;
          break;
        case Role::kTime:
          if (spec.time_reference == TimeReference::kAbsolute) {
            // Whole seconds and fraction added in double: the nearest double
            // to the absolute time.
            const int64_t abs_ns = scan.stamp_ns + p.dt_ns;
            v = static_cast<double>(abs_ns / kNsPerSecond) +
                static_cast<double>(abs_ns % kNsPerSecond) * 1e-9;
          } else {
            v = static_cast<double>(p.dt_ns) / ns_per_unit;
          }
          if (f.type != PointFieldType::kFloat32 && f.type != PointFieldType::kFloat64 &&
              p.dt_ns < 0) {
            return Status::Error("point " + std::to_string(i) + " has a negative time " +
                                 std::to_string(p.dt_ns) + " ns; the " + spec.name +
                                 " layout stores unsigned times");
          }
          break;
        case Role::kZero:
          v = 0.0;
          break;
      }
      StoreAs(dst + f.offset, f.type, v, swap);
    }
  }
  return out;
}

}  // namespace lvicalib
