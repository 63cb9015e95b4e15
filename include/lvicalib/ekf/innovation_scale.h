// Covariance matching of one measurement family's noise from its
// innovations (Mehra 1972's idea, in its simplest robust form): a filter
// whose measurement noise R is right has normalised innovations squared
// NIS = y^T S^-1 y, S = H P H^T + R, distributed chi-square with the
// measurement's DoF, so their median is that distribution's median. Over
// every `block` NIS values (gated updates included: they are the evidence),
// the scale s on R becomes the median, over all updates so far, of NIS_k s_k
// (each NIS times the scale it was computed with) over the chi-square
// median, and never falls below 1: R from the sensor's own model is a lower
// bound, never loosened into over-confidence by a lucky block. With S =
// H P H^T + s R and the true noise alpha R, NIS_k s_k is chi-square times
// s_k (alpha + beta) / (s_k + beta) (beta: H P H^T against R), which is
// alpha chi-square at s_k = alpha: the fixed point is exact, and the
// estimate sharpens with the recording (a block-by-block multiplicative
// step instead random-walks upwards against the floor: 1.54 for a true 1
// after 600 updates, tests/ekf/innovation_scale_test.cc).
#pragma once

#include <vector>

namespace lvicalib {

class InnovationScale {
 public:
  /// `dof`: the measurement's rows; `block`: NIS values per step (0: off).
  InnovationScale(int dof, int block);

  /// One update's NIS, computed with R times scale().
  void Add(double nis);
  /// The factor on R (>= 1).
  double scale() const { return scale_; }
  int steps() const { return steps_; }

 private:
  int block_;
  double chi2_median_;
  double scale_ = 1.0;
  int steps_ = 0;
  std::vector<double> scaled_nis_;
};

}  // namespace lvicalib
