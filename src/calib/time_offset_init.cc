#include "lvicalib/calib/time_offset_init.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "lvicalib/units.h"

namespace lvicalib {

std::string TimeOffsetEstimate::Describe() const {
  char buf[200];
  std::snprintf(buf, sizeof(buf), "dt = %+.3f ms (1-sigma %.3f ms, %d intervals, angle RMS %.4f deg; %.4f deg at 0)",
                dt_s * 1e3, sigma_s * 1e3, intervals, rms_rad * kDegPerRad, zero_rms_rad * kDegPerRad);
  return buf;
}

namespace {

// Mean squared angle residual at offset dt over the usable intervals.
double Cost(const std::vector<RotationInterval>& iv, const PoseTrajectory& gyro, double dt_s) {
  const int64_t dt = SecondsToNs(dt_s);
  double sum = 0;
  for (const auto& i : iv) {
    const double a = AngleBetween(gyro.At(i.t_a_ns + dt).q, gyro.At(i.t_b_ns + dt).q);
    sum += (i.angle_rad - a) * (i.angle_rad - a);
  }
  return sum / static_cast<double>(iv.size());
}

// The vertex of the parabola through (x - h, a), (x, b), (x + h, c), clamped
// to [x - h, x + h]; the curvature in *second.
double ParabolaVertex(double x, double h, double a, double b, double c, double* second) {
  const double denom = a - 2 * b + c;
  *second = denom / (h * h);
  if (denom <= 0) return x;
  const double off = 0.5 * h * (a - c) / denom;
  return x + std::max(-h, std::min(h, off));
}

}  // namespace

StatusOr<TimeOffsetEstimate> EstimateTimeOffset(const std::vector<RotationInterval>& intervals,
                                                const PoseTrajectory& gyro, const TimeOffsetSearchOptions& o,
                                                int min_intervals) {
  if (!(o.max_abs_s > 0) || !(o.step_s > 0) || o.step_s > o.max_abs_s) {
    return Status::Error("time offset search: max_abs_s and step_s should be positive with step_s <= max_abs_s");
  }
  if (gyro.empty()) return Status::Error("time offset search: no gyro trajectory");
  // Only intervals inside the gyro's span at every searched offset.
  const int64_t margin = SecondsToNs(o.max_abs_s + o.step_s);
  std::vector<RotationInterval> iv;
  double turned = 0;
  for (const auto& i : intervals) {
    if (i.t_b_ns <= i.t_a_ns || !std::isfinite(i.angle_rad)) continue;
    if (i.t_a_ns - margin < gyro.start_ns() || i.t_b_ns + margin > gyro.end_ns()) continue;
    iv.push_back(i);
    turned += i.angle_rad;
  }
  if (static_cast<int>(iv.size()) < min_intervals) {
    return Status::Error("time offset search: only " + std::to_string(iv.size()) + " of " +
                         std::to_string(intervals.size()) + " sensor intervals lie " +
                         std::to_string(o.max_abs_s) + " s inside the IMU stream (need " +
                         std::to_string(min_intervals) + ")");
  }
  if (turned < kRadPerDeg) {
    return Status::Error("time offset search: the sensor turned through only " +
                         std::to_string(turned * kDegPerRad) +
                         " deg in all: its clock cannot be correlated with the gyro's");
  }
  // Coarse grid.
  const int n = static_cast<int>(std::floor(o.max_abs_s / o.step_s));
  double best = std::numeric_limits<double>::infinity();
  int best_k = 0;
  for (int k = -n; k <= n; ++k) {
    const double c = Cost(iv, gyro, k * o.step_s);
    if (c < best) {
      best = c;
      best_k = k;
    }
  }
  // Refine: a parabola on the grid, then a finer grid around its vertex.
  double x = best_k * o.step_s, h = o.step_s, curvature = 0;
  for (int level = 0, guard = 0; level < 3 && guard < 200; ++level, ++guard) {
    const double a = Cost(iv, gyro, x - h), b = Cost(iv, gyro, x), c = Cost(iv, gyro, x + h);
    if (a < b && a <= c) {
      x -= h;  // the minimum moved: re-centre at this scale
      --level;
      if (std::abs(x) > o.max_abs_s + o.step_s) break;
      continue;
    }
    if (c < b) {
      x += h;
      --level;
      if (std::abs(x) > o.max_abs_s + o.step_s) break;
      continue;
    }
    x = ParabolaVertex(x, h, a, b, c, &curvature);
    h *= 0.1;
  }
  TimeOffsetEstimate out;
  out.dt_s = x;
  out.intervals = static_cast<int>(iv.size());
  const double c0 = Cost(iv, gyro, x);
  out.rms_rad = std::sqrt(c0);
  out.zero_rms_rad = std::sqrt(Cost(iv, gyro, 0.0));
  // Curvature at the final scale (h was divided once more after it).
  out.sigma_s = curvature > 0 ? std::sqrt(2.0 * c0 / (out.intervals * curvature)) : o.step_s;
  return out;
}

}  // namespace lvicalib
