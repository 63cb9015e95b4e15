#include "lvicalib/still_detection.h"

#include <algorithm>
#include <cmath>

#include "lvicalib/time.h"

namespace lvicalib {

StillThresholds StillThresholdsFor(const StillStartOptions& o, double rate_hz) {
  if (o.gyroscope_noise_density > 0 && o.accelerometer_noise_density > 0 && rate_hz > 0) {
    // The total spread of 3 axes at rest: sqrt(3) times one axis' sigma.
    return {o.spread_sigmas * std::sqrt(3.0 * rate_hz) * o.gyroscope_noise_density,
            o.spread_sigmas * std::sqrt(3.0 * rate_hz) * o.accelerometer_noise_density};
  }
  return {o.gyro_spread, o.accel_spread};
}

void ImuWindowSpread::Add(const ImuSample& s) {
  ++n;
  sum_w += s.omega_I;
  sum_w2 += s.omega_I.cwiseAbs2();
  sum_a += s.accel_I;
  sum_a2 += s.accel_I.cwiseAbs2();
}

namespace {
double Spread(const Vec3& sum, const Vec3& sum2, int64_t n) {
  if (n == 0) return 0;
  return std::sqrt(std::max(0.0, (sum2 / n - (sum / n).cwiseAbs2()).sum()));
}
}  // namespace

double ImuWindowSpread::GyroSpread() const { return Spread(sum_w, sum_w2, n); }
double ImuWindowSpread::AccelSpread() const { return Spread(sum_a, sum_a2, n); }

StillSpan FindStillStart(const std::vector<ImuSample>& s, const StillStartOptions& o) {
  StillSpan out;
  if (s.size() < 2) return out;
  const double span = NsToSeconds(s.back().t_ns - s.front().t_ns);
  out.thresholds = StillThresholdsFor(o, span > 0 ? (s.size() - 1) / span : 0.0);
  const int64_t window_ns = SecondsToNs(o.window_s);
  // Grow the span a window at a time while each window is still.
  size_t i = 0;
  while (i < s.size()) {
    const int64_t w0 = s[i].t_ns;
    ImuWindowSpread w;
    size_t j = i;
    for (; j < s.size() && s[j].t_ns - w0 < window_ns; ++j) w.Add(s[j]);
    if (w.n < ImuWindowSpread::kMinSamples || j == s.size()) break;
    if (i == 0) {
      out.first_gyro_spread = w.GyroSpread();
      out.first_accel_spread = w.AccelSpread();
    }
    if (!w.IsStill(out.thresholds)) break;
    out.end = j;
    i = j;
  }
  out.duration_s = out.end > 0 ? NsToSeconds(s[out.end - 1].t_ns - s.front().t_ns) : 0.0;
  return out;
}

}  // namespace lvicalib
