// Time stamps (STYLE.md section 1): stored as int64 nanoseconds on the clock
// of the recording (ROS header stamps), computed in double seconds relative to
// the first sample of the recording.
//
// A time offset maps clocks the way a transform maps points:
//   t_I = t_C + dt_I_C   (camera stamp to IMU clock).
#pragma once

#include <cstdint>

namespace lvicalib {

constexpr int64_t kNsPerSecond = 1000000000;

inline double NsToSeconds(int64_t ns) { return static_cast<double>(ns) * 1e-9; }
inline int64_t SecondsToNs(double s) {
  return static_cast<int64_t>(s * 1e9 + (s >= 0.0 ? 0.5 : -0.5));
}

/// Converts absolute nanosecond stamps to double seconds since a fixed origin
/// (the first sample of the recording), keeping full precision: the
/// subtraction is done in int64 before the conversion to double.
class TimeBase {
 public:
  TimeBase() = default;
  explicit TimeBase(int64_t origin_ns) : origin_ns_(origin_ns) {}
  int64_t origin_ns() const { return origin_ns_; }
  double Seconds(int64_t t_ns) const { return NsToSeconds(t_ns - origin_ns_); }
  int64_t Ns(double seconds) const { return origin_ns_ + SecondsToNs(seconds); }

 private:
  int64_t origin_ns_ = 0;
};

}  // namespace lvicalib
