#include "lvicalib/frontend/board_plane.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>

#include "lvicalib/units.h"

namespace lvicalib {

void FitPlane(const std::vector<Vec3>& pts, Vec3* n, double* d, double* rms) {
  Vec3 mean = Vec3::Zero();
  for (const auto& p : pts) mean += p;
  mean /= std::max<size_t>(1, pts.size());
  Mat3 cov = Mat3::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
  *n = es.eigenvectors().col(0);
  *d = -n->dot(mean);
  if (*d < 0) {
    *n = -*n;
    *d = -*d;
  }
  *rms = std::sqrt(std::max(0.0, es.eigenvalues()(0)) / std::max<size_t>(1, pts.size()));
}

RangeNoisePlaneFit FitPlaneWithRangeNoise(const std::vector<Vec3>& pts, int iterations) {
  RangeNoisePlaneFit out;
  const size_t N = pts.size();
  if (N < 4) return out;
  Vec3 c = Vec3::Zero();
  std::vector<Vec3> b(N);
  Mat3 scatter = Mat3::Zero(), beams = Mat3::Zero();
  for (size_t i = 0; i < N; ++i) {
    c += pts[i];
    b[i] = pts[i].norm() > 0 ? Vec3(pts[i].normalized()) : Vec3::Zero();
    beams += b[i] * b[i].transpose();
  }
  c /= static_cast<double>(N);
  for (const auto& p : pts) scatter += (p - c) * (p - c).transpose();
  // E[sum (dp_i - dc)(dp_i - dc)^T] = sigma_r^2 (1 - 1/N) sum b_i b_i^T.
  beams *= 1.0 - 1.0 / static_cast<double>(N);
  Eigen::SelfAdjointEigenSolver<Mat3> es(scatter);
  Vec3 n = es.eigenvectors().col(0);
  double sigma_r2 = 0;
  for (int it = 0; it <= iterations; ++it) {
    double sum_r2 = 0, sum_w = 0;
    for (size_t i = 0; i < N; ++i) {
      const double r = n.dot(pts[i] - c);
      sum_r2 += r * r;
      sum_w += std::pow(n.dot(b[i]), 2);
    }
    sigma_r2 = sum_w > 0 ? sum_r2 / sum_w * static_cast<double>(N) / static_cast<double>(N - 3) : 0.0;
    if (it == iterations) break;
    es.compute(scatter - sigma_r2 * beams);
    n = es.eigenvectors().col(0);
  }
  // First-order covariance of [a_1, a_2, c_n] (see the header).
  const Vec3 u[2] = {es.eigenvectors().col(1), es.eigenvectors().col(2)};
  const double lambda[2] = {std::max(es.eigenvalues()(1), 1e-12), std::max(es.eigenvalues()(2), 1e-12)};
  Mat3 C3 = Mat3::Zero();
  for (size_t i = 0; i < N; ++i) {
    const Vec3 q = pts[i] - c;
    const Vec3 g(-u[0].dot(q) / lambda[0], -u[1].dot(q) / lambda[1], 1.0 / static_cast<double>(N));
    C3 += sigma_r2 * std::pow(n.dot(b[i]), 2) * g * g.transpose();
  }
  out.n = n;
  out.d = -n.dot(c);
  if (out.d < 0) {
    out.n = -out.n;
    out.d = -out.d;
  }
  // d n = a_1 u_1 + a_2 u_2, d d = -d n . c - d c_n; flipping n flips all
  // four rows together, which the covariance does not see.
  Eigen::Matrix<double, 4, 3> M = Eigen::Matrix<double, 4, 3>::Zero();
  M.block<3, 1>(0, 0) = u[0];
  M.block<3, 1>(0, 1) = u[1];
  M(3, 0) = -u[0].dot(c);
  M(3, 1) = -u[1].dot(c);
  M(3, 2) = -1.0;
  out.covariance = M * C3 * M.transpose();
  out.centroid = c;
  out.range_sigma_m = std::sqrt(sigma_r2);
  double sum_r2 = 0;
  for (const auto& p : pts) sum_r2 += std::pow(out.n.dot(p) + out.d, 2);
  out.rms_m = std::sqrt(sum_r2 / static_cast<double>(N));
  return out;
}

namespace {

// The placement [a, a + w] of a window of width w over the sorted values s
// holding the most of them: the middle of the optimal placements (from the
// lowest whose left edge is at a value to the highest whose right edge is).
double WindowCentre(const std::vector<double>& s, double w) {
  size_t best = 0;
  double lo = s.front(), hi = s.front();
  for (size_t i = 0, j = 0; i < s.size(); ++i) {  // left edge at s[i]
    while (j < s.size() && s[j] <= s[i] + w) ++j;
    if (j - i > best) {
      best = j - i;
      lo = s[i];
    }
  }
  for (size_t j = s.size(), i = s.size(); j-- > 0;) {  // right edge at s[j]
    while (i > 0 && s[i - 1] >= s[j] - w) --i;
    if (j + 1 - i == best) {
      hi = s[j] - w;
      break;
    }
  }
  return 0.5 * (lo + std::max(lo, hi)) + 0.5 * w;
}

}  // namespace

std::vector<Vec3> WithinOutline(const std::vector<Vec3>& inliers, const BoardPrediction& pred,
                                const RangeNoisePlaneFit& fit, double sigmas) {
  if (inliers.empty()) return inliers;
  const Vec3 o = pred.T_L_Bc.t;
  const Vec3 x = pred.T_L_Bc.R().col(0), y = pred.T_L_Bc.R().col(1);
  std::vector<double> u(inliers.size()), v(inliers.size());
  for (size_t i = 0; i < inliers.size(); ++i) {
    u[i] = x.dot(inliers[i] - o);
    v[i] = y.dot(inliers[i] - o);
  }
  std::vector<double> su = u, sv = v;
  std::sort(su.begin(), su.end());
  std::sort(sv.begin(), sv.end());
  const double cu = WindowCentre(su, pred.width_m), cv = WindowCentre(sv, pred.height_m);
  std::vector<Vec3> kept;
  kept.reserve(inliers.size());
  for (size_t i = 0; i < inliers.size(); ++i) {
    const double cos_b = std::min(1.0, std::abs(fit.n.dot(inliers[i].normalized())));
    const double margin = sigmas * fit.range_sigma_m * std::sqrt(1.0 - cos_b * cos_b);
    if (std::abs(u[i] - cu) <= 0.5 * pred.width_m + margin && std::abs(v[i] - cv) <= 0.5 * pred.height_m + margin) {
      kept.push_back(inliers[i]);
    }
  }
  return kept;
}

StatusOr<LidarBoardPlane> ExtractBoardPlane(const std::vector<Vec3>& pts,
                                            const BoardPrediction& pred,
                                            const BoardPlaneOptions& o) {
  const Pose T_B_L = pred.T_L_Bc.Inverse();
  // The predicted rectangle (x along the board's width) with a margin, and
  // a band around its plane.
  const double hx = 0.5 * pred.width_m + o.margin_m, hy = 0.5 * pred.height_m + o.margin_m;
  std::vector<Vec3> region;
  for (const auto& p : pts) {
    const Vec3 q = T_B_L * p;
    if (std::abs(q.z()) <= o.band_m && std::abs(q.x()) <= hx && std::abs(q.y()) <= hy) {
      region.push_back(p);
    }
  }
  if (static_cast<int>(region.size()) < o.min_inliers) {
    return Status::Error("only " + std::to_string(region.size()) +
                         " points near the predicted board (need " + std::to_string(o.min_inliers) + ")");
  }
  const double threshold = o.Threshold();
  // RANSAC, deterministic.
  std::mt19937 rng(12345);
  std::uniform_int_distribution<size_t> pick(0, region.size() - 1);
  size_t best = 0;
  Vec3 best_n = Vec3::UnitZ();
  double best_d = 0;
  for (int it = 0; it < o.ransac_iterations; ++it) {
    const Vec3& a = region[pick(rng)];
    const Vec3& b = region[pick(rng)];
    const Vec3& c = region[pick(rng)];
    Vec3 n = (b - a).cross(c - a);
    if (n.norm() < 1e-6) continue;
    n.normalize();
    const double d = -n.dot(a);
    size_t count = 0;
    for (const auto& p : region) count += std::abs(n.dot(p) + d) < threshold;
    if (count > best) {
      best = count;
      best_n = n;
      best_d = d;
    }
  }
  LidarBoardPlane out;
  for (const auto& p : region) {
    if (std::abs(best_n.dot(p) + best_d) < threshold) out.inliers.push_back(p);
  }
  if (static_cast<int>(out.inliers.size()) < o.min_inliers) {
    return Status::Error("no plane with " + std::to_string(o.min_inliers) + " points near the predicted board (best " +
                         std::to_string(out.inliers.size()) + ")");
  }
  RangeNoisePlaneFit fit = FitPlaneWithRangeNoise(out.inliers);
  for (int it = 0; it < o.refit_iterations; ++it) {
    std::vector<Vec3> again;
    for (const auto& p : region) {
      const double spread = fit.range_sigma_m * std::abs(fit.n.dot(p.normalized()));
      if (std::abs(fit.n.dot(p) + fit.d) < o.refit_sigmas * std::max(spread, 1e-6)) again.push_back(p);
    }
    if (static_cast<int>(again.size()) < o.min_inliers) break;
    out.inliers = std::move(again);
    fit = FitPlaneWithRangeNoise(out.inliers);
  }
  auto adopt = [&out](const RangeNoisePlaneFit& f) {
    out.n_L = f.n;
    out.d_L = f.d;
    out.rms_m = f.rms_m;
    out.covariance = f.covariance;
    out.centroid_L = f.centroid;
  };
  adopt(fit);
  // Checks against the prediction and the board's size.
  const Vec3 n_pred = pred.T_L_Bc.R().col(2);
  const double angle = std::acos(std::min(1.0, std::abs(n_pred.dot(out.n_L)))) * kDegPerRad;
  if (angle > o.max_angle_deg) {
    return Status::Error("plane tilted " + std::to_string(angle) + " deg from the predicted board");
  }
  Vec3 mean = Vec3::Zero();
  for (const auto& p : out.inliers) mean += p;
  mean /= out.inliers.size();
  Mat3 cov = Mat3::Zero();
  for (const auto& p : out.inliers) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
  // Extents along the two in-plane principal directions, between the 1% and
  // 99% quantiles (a board stand or a hand reaching in adds a thin strip).
  double ext[2];
  std::vector<double> s(out.inliers.size());
  for (int k = 0; k < 2; ++k) {
    const Vec3 axis = es.eigenvectors().col(2 - k);
    for (size_t i = 0; i < s.size(); ++i) s[i] = axis.dot(out.inliers[i] - mean);
    std::sort(s.begin(), s.end());
    ext[k] = s[s.size() * 99 / 100] - s[s.size() / 100];
  }
  const double big = std::max(pred.width_m, pred.height_m), small = std::min(pred.width_m, pred.height_m);
  if (ext[0] > std::hypot(big, small) + o.max_size_excess_m || ext[1] > big + o.max_size_excess_m ||
      ext[1] > std::hypot(big, small) + o.max_size_excess_m) {
    return Status::Error("plane of " + std::to_string(ext[0]) + " x " + std::to_string(ext[1]) +
                         " m is larger than the " + std::to_string(big) + " x " + std::to_string(small) +
                         " m board");
  }
  if (ext[0] < o.min_coverage * big) {
    return Status::Error("plane of " + std::to_string(ext[0]) + " m covers too little of the board");
  }
  // The checks above ran on every inlier (a wall cut to the board's
  // outline would pass them); the plane is the board's alone.
  if (o.trim_to_outline) {
    std::vector<Vec3> kept = WithinOutline(out.inliers, pred, fit, o.refit_sigmas);
    if (kept.size() < out.inliers.size() && static_cast<int>(kept.size()) >= o.min_inliers) {
      out.inliers = std::move(kept);
      adopt(FitPlaneWithRangeNoise(out.inliers));
    }
  }
  return out;
}

}  // namespace lvicalib
