#include "lvicalib/ekf/innovation_scale.h"

#include <algorithm>

#include "lvicalib/ekf/extrinsic_ekf.h"

namespace lvicalib {

InnovationScale::InnovationScale(int dof, int block) : block_(block), chi2_median_(ChiSquareQuantile(dof, 0.5)) {}

void InnovationScale::Add(double nis) {
  if (block_ <= 0) return;
  scaled_nis_.push_back(nis * scale_);
  if (static_cast<int>(scaled_nis_.size()) % block_ != 0) return;
  std::vector<double> v = scaled_nis_;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  scale_ = std::max(1.0, v[v.size() / 2] / chi2_median_);
  ++steps_;
}

}  // namespace lvicalib
