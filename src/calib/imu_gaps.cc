#include "lvicalib/calib/imu_gaps.h"

#include <algorithm>
#include <cstdio>

#include "lvicalib/time.h"

namespace lvicalib {

std::string ImuGapReport::Describe() const {
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "%d gap(s) longer than the limit in the IMU stream (median period %.2f ms), the largest %.3f s "
                "after %lld ns; calibrating on the longest continuous stretch, samples %zu to %zu of %zu",
                gaps, 1e3 * median_period_s, largest_gap_s, static_cast<long long>(largest_gap_at_ns), kept_begin,
                kept_end, input_samples);
  return buf;
}

ImuGapReport KeepLongestContinuousStretch(std::vector<ImuSample>* imu, const ImuGapOptions& options) {
  ImuGapReport r;
  r.input_samples = imu->size();
  r.kept_end = imu->size();
  if (imu->size() < 3) return r;
  std::vector<int64_t> dt(imu->size() - 1);
  for (size_t i = 0; i + 1 < imu->size(); ++i) dt[i] = (*imu)[i + 1].t_ns - (*imu)[i].t_ns;
  std::vector<int64_t> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const int64_t median = sorted[sorted.size() / 2];
  r.median_period_s = NsToSeconds(median);
  const double limit = options.max_gap_periods * static_cast<double>(median);
  size_t best_begin = 0, best_end = 0, begin = 0;
  for (size_t i = 0; i <= dt.size(); ++i) {
    const bool gap = i < dt.size() && static_cast<double>(dt[i]) > limit;
    if (gap) {
      ++r.gaps;
      if (NsToSeconds(dt[i]) > r.largest_gap_s) {
        r.largest_gap_s = NsToSeconds(dt[i]);
        r.largest_gap_at_ns = (*imu)[i].t_ns;
      }
    }
    if (gap || i == dt.size()) {
      const size_t end = i + 1;  // samples [begin, end) have no gap inside
      if ((*imu)[end - 1].t_ns - (*imu)[begin].t_ns > (best_end > best_begin ? (*imu)[best_end - 1].t_ns - (*imu)[best_begin].t_ns : -1)) {
        best_begin = begin;
        best_end = end;
      }
      begin = i + 1;
    }
  }
  r.kept_begin = best_begin;
  r.kept_end = best_end;
  if (r.gaps > 0) {
    std::vector<ImuSample> kept(imu->begin() + static_cast<std::ptrdiff_t>(best_begin),
                                imu->begin() + static_cast<std::ptrdiff_t>(best_end));
    imu->swap(kept);
  }
  return r;
}

}  // namespace lvicalib
