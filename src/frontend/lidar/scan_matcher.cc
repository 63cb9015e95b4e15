#include "lvicalib/frontend/scan_matcher.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/ndt.h>

#include <Eigen/Eigenvalues>

#include "lvicalib/logging.h"
#include "lvicalib/threads.h"
#include "lvicalib/units.h"

namespace lvicalib {

ScanMatcherOptions MatcherOptionsFor(const LidarScan& scan, ScanMatcherOptions o) {
  uint16_t max_ring = 0;
  for (const auto& p : scan.points) max_ring = std::max(max_ring, p.ring);
  const int rings = std::max<int>(max_ring + 1, static_cast<int>(scan.height));
  if (rings < 24) {
    o.plane_cell_m = std::max(o.plane_cell_m, 1.0);
    o.min_inlier_fraction = std::min(o.min_inlier_fraction, 0.3);
  }
  return o;
}

bool PastKeyframe(const ScanMatcherOptions& o, const Pose& T_L1_Lkf, const Pose& T_L1_Lk) {
  const Vec6 moved = Minus(T_L1_Lk, T_L1_Lkf);
  return moved.tail<3>().norm() > o.keyframe_distance_m || moved.head<3>().norm() * kDegPerRad > o.keyframe_angle_deg;
}

std::string MatcherKindName(MatcherKind k) {
  switch (k) {
    case MatcherKind::kPointToPlane:
      return "point-to-plane";
    case MatcherKind::kGicp:
      return "gicp";
    case MatcherKind::kNdt:
      return "ndt";
  }
  return "?";
}

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

Cloud::Ptr ToCloud(const PointsL& pts) {
  Cloud::Ptr c(new Cloud);
  c->reserve(pts.size());
  for (const auto& p : pts) c->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return c;
}

Eigen::Matrix4f ToMatrix(const Pose& T) { return T.Matrix().cast<float>(); }

Pose FromMatrix(const Eigen::Matrix4f& M) { return Pose::FromMatrix(M.cast<double>()); }

}  // namespace

/// The map as voxels of local planes: per cell the running sums of the
/// points in it, and the plane (mean, normal) when they are flat.
class PlaneVoxelMap {
 public:
  /// `noise_m` is sigma_n (0: only the scale-free flatness test).
  PlaneVoxelMap(double cell_m, const ScanMatcherOptions& o, double noise_m)
      : inv_(1.0 / cell_m), flat_ratio_(o.flat_ratio), max_thickness2_(std::pow(o.flat_thickness_sigmas * noise_m, 2)),
        extent_ratio2_(o.min_extent_ratio * o.min_extent_ratio) {}

  /// sigma_n from one sweep: the median thickness sqrt(lambda_min) of the
  /// flattest third (by lambda_min / lambda_mid) of its cells of at least 10
  /// points; 0 with fewer than 9 such cells.
  static double MeasureNoise(const std::vector<Vec3>& pts, double cell_m) {
    ScanMatcherOptions o;
    PlaneVoxelMap m(cell_m, o, 0.0);
    m.Insert(pts);
    std::vector<std::pair<double, double>> cells;  // (ratio, thickness)
    for (const auto& [key, c] : m.cells_) {
      if (c.n < 10) continue;
      const Vec3 mean = c.sum / c.n;
      const Mat3 cov = c.outer / c.n - mean * mean.transpose();
      const Vec3 ev = Eigen::SelfAdjointEigenSolver<Mat3>(cov, Eigen::EigenvaluesOnly).eigenvalues();
      if (!(ev(1) > 0)) continue;
      cells.emplace_back(std::max(0.0, ev(0)) / ev(1), std::sqrt(std::max(0.0, ev(0))));
    }
    if (cells.size() < 9) return 0.0;
    std::sort(cells.begin(), cells.end());
    std::vector<double> flat;
    for (size_t i = 0; i < cells.size() / 3; ++i) flat.push_back(cells[i].second);
    std::nth_element(flat.begin(), flat.begin() + flat.size() / 2, flat.end());
    return flat[flat.size() / 2];
  }

  /// Adds the points to their cells (sign +1), or takes points added before
  /// out again (sign -1), and refits the cells touched.
  void Insert(const std::vector<Vec3>& pts, int sign = 1) {
    std::vector<Key> touched;
    for (const Vec3& p : pts) {
      const Key k = KeyOf(p);
      Cell& c = cells_[k];
      c.sum += sign * p;
      c.outer += sign * (p * p.transpose());
      c.n += sign;
      if (!c.dirty) {
        c.dirty = true;
        touched.push_back(k);
      }
    }
    for (const Key& k : touched) Update(&cells_[k]);
  }

  struct Plane {
    Vec3 mean, normal;
  };

  /// The plane of the cell holding q, if it is flat.
  const Plane* Find(const Vec3& q) const {
    auto it = cells_.find(KeyOf(q));
    if (it == cells_.end() || !it->second.flat) return nullptr;
    return &it->second.plane;
  }
  size_t size() const { return cells_.size(); }

 private:
  struct Key {
    int64_t x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash {
    size_t operator()(const Key& k) const {
      return static_cast<size_t>(k.x * 73856093 ^ k.y * 19349663 ^ k.z * 83492791);
    }
  };
  struct Cell {
    Vec3 sum = Vec3::Zero();
    Mat3 outer = Mat3::Zero();
    int n = 0;
    bool dirty = false, flat = false;
    Plane plane;
  };
  Key KeyOf(const Vec3& p) const {
    return Key{static_cast<int64_t>(std::floor(p.x() * inv_)), static_cast<int64_t>(std::floor(p.y() * inv_)),
               static_cast<int64_t>(std::floor(p.z() * inv_))};
  }
  void Update(Cell* c) const {
    c->dirty = false;
    if (c->n < 5) {
      c->flat = false;
      return;
    }
    const Vec3 mean = c->sum / c->n;
    const Mat3 cov = c->outer / c->n - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
    const Vec3 ev = es.eigenvalues();
    // Flat: thin across and extended, or as thin as the noise explains and
    // clearly extended (ScanMatcherOptions).
    c->flat = ev(1) > 1e-5 && (ev(0) < flat_ratio_ * ev(1) ||
                               (ev(0) < max_thickness2_ && ev(0) * extent_ratio2_ < ev(1)));
    c->plane.mean = mean;
    c->plane.normal = es.eigenvectors().col(0);
  }
  double inv_;
  double flat_ratio_, max_thickness2_, extent_ratio2_;
  std::unordered_map<Key, Cell, Hash> cells_;
};

struct ScanToMapMatcher::Impl {
  ScanMatcherOptions o;
  std::unique_ptr<PlaneVoxelMap> planes;
  PointsL map_points;  // in L1
  Cloud::Ptr map;
  pcl::KdTreeFLANN<pcl::PointXYZ> kdtree;
  std::vector<Eigen::Vector3f> normals;  // per map point, unit, or zero if not planar
  std::unique_ptr<pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>> gicp;
  std::unique_ptr<pcl::NormalDistributionsTransform<pcl::PointXYZ, pcl::PointXYZ>> ndt;
  bool started = false;
  bool frozen = false;  // FreezeMap: Add only matches
  double noise_m = 0;  // sigma_n in use
  double planar_share = 1;  // share of the first sweep's points in plane cells of its own map
  double first_fitness_m2 = -1;  // the first converged match's mean squared residual
  Pose last_keyframe;
  std::optional<Pose> last_pose, prev_pose;
  int64_t last_stamp = 0, prev_stamp = 0;

  void RebuildMap() {
    map_points = VoxelDownsample(map_points, o.map_voxel_m);
    map = ToCloud(map_points);
    kdtree.setInputCloud(map);
    // Local plane normals from the 10 nearest map points.
    normals.assign(map_points.size(), Eigen::Vector3f::Zero());
    std::vector<int> idx;
    std::vector<float> d2;
    for (size_t i = 0; i < map_points.size(); ++i) {
      if (kdtree.nearestKSearch(map->points[i], 10, idx, d2) < 6) continue;
      Eigen::Vector3f mean = Eigen::Vector3f::Zero();
      for (int j : idx) mean += map_points[j];
      mean /= idx.size();
      Eigen::Matrix3f cov = Eigen::Matrix3f::Zero();
      for (int j : idx) cov += (map_points[j] - mean) * (map_points[j] - mean).transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> es(cov);
      if (es.eigenvalues()(0) < 0.1f * es.eigenvalues()(1)) normals[i] = es.eigenvectors().col(0);
    }
    if (o.kind == MatcherKind::kGicp) {
      gicp = std::make_unique<pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>>();
      gicp->setMaxCorrespondenceDistance(o.max_correspondence_m);
      gicp->setMaximumIterations(o.max_iterations);
      gicp->setTransformationEpsilon(1e-8);
      gicp->setEuclideanFitnessEpsilon(1e-8);
      gicp->setInputTarget(map);
    } else {
      ndt = std::make_unique<pcl::NormalDistributionsTransform<pcl::PointXYZ, pcl::PointXYZ>>();
      ndt->setResolution(static_cast<float>(o.ndt_resolution_m));
      ndt->setStepSize(0.1);
      ndt->setTransformationEpsilon(1e-6);
      ndt->setMaximumIterations(o.max_iterations);
      ndt->setInputTarget(map);
    }
  }

  void AddKeyframe(const PointsL& pts, const Pose& T_L1_Lk) {
    const Eigen::Matrix3f R = T_L1_Lk.R().cast<float>();
    const Eigen::Vector3f t = T_L1_Lk.t.cast<float>();
    if (o.kind == MatcherKind::kPointToPlane) {
      if (!planes) planes = std::make_unique<PlaneVoxelMap>(o.plane_cell_m, o, noise_m);
      std::vector<Vec3> world;
      world.reserve(pts.size());
      for (const auto& p : pts) world.push_back(T_L1_Lk * p.cast<double>());
      planes->Insert(world);
    } else {
      for (const auto& p : pts) map_points.push_back(R * p + t);
      RebuildMap();
    }
    last_keyframe = T_L1_Lk;
  }

  /// Gauss-Newton on point-to-plane residuals against the voxel planes, with
  /// a shrinking gate and Huber weights. Returns the pose; fills fitness
  /// (mean squared residual of the inliers), information and RMS.
  /// One Gauss-Newton step's sums over a share of the sweep's points.
  struct PlaneSums {
    Mat6 H = Mat6::Zero();
    Vec6 b = Vec6::Zero();
    double sum_r2 = 0;
    int inliers = 0;
  };

  /// The sums over pts[begin, end) at T, with the residual gate and Huber's
  /// scale, m.
  PlaneSums PointToPlaneSums(const PointsL& pts, size_t begin, size_t end, const Pose& T, double gate,
                             double huber) const {
    PlaneSums s;
    const Mat3 R = T.R();
    for (size_t i = begin; i < end; ++i) {
      const Vec3 p = pts[i].cast<double>();
      const Vec3 q = R * p + T.t;
      const PlaneVoxelMap::Plane* pl = planes->Find(q);
      if (pl == nullptr) continue;
      const double r = pl->normal.dot(q - pl->mean);
      if (std::abs(r) > gate) continue;
      const double w = std::abs(r) <= huber ? 1.0 : huber / std::abs(r);
      Eigen::Matrix<double, 1, 6> J;
      J.leftCols<3>() = -pl->normal.transpose() * R * Skew(p);
      J.rightCols<3>() = pl->normal.transpose();
      s.H += w * J.transpose() * J;
      s.b += w * J.transpose() * r;
      s.sum_r2 += r * r;
      ++s.inliers;
    }
    return s;
  }

  Pose AlignPointToPlane(const PointsL& pts, const Pose& guess, ScanMatch* out) const {
    Pose T = guess;
    const double gates[] = {0.5, 0.3, 0.2, 0.1, 0.1, 0.1, 0.1, 0.1};  // the prediction's error, m
    const double gate_floor = o.gate_sigmas * noise_m, huber = o.huber_sigmas * noise_m;
    // The points in a fixed number of shares, summed in order: the result is
    // the same for any number of threads.
    constexpr int kShares = 16;
    const int threads = WorkerThreads(o.threads);
    std::array<PlaneSums, kShares> shares;
    PlaneSums sum;
    out->converged = false;
    for (int it = 0; it < o.max_iterations; ++it) {
      const double gate = std::max(gates[std::min<int>(it, 7)], gate_floor);
      const size_t n = pts.size();
#pragma omp parallel for schedule(static) num_threads(threads)
      for (int c = 0; c < kShares; ++c) {
        shares[c] = PointToPlaneSums(pts, n * c / kShares, n * (c + 1) / kShares, T, gate, huber);
      }
      sum = PlaneSums{};
      for (const PlaneSums& c : shares) {
        sum.H += c.H;
        sum.b += c.b;
        sum.sum_r2 += c.sum_r2;
        sum.inliers += c.inliers;
      }
      if (sum.inliers < o.min_inliers) break;
      // H is a sum of J^T J: positive semi-definite unless a point was not
      // finite. A failed factorisation ends the match (not converged).
      const Eigen::LDLT<Mat6> ldlt(sum.H);
      if (ldlt.info() != Eigen::Success) break;
      const Vec6 delta = -ldlt.solve(sum.b);
      if (!delta.allFinite()) break;
      T = Plus(T, delta);
      if (it >= 3 && delta.head<3>().norm() < 1e-7 && delta.tail<3>().norm() < 1e-6) {
        out->converged = true;
        break;
      }
    }
    const int inliers = sum.inliers;
    if (inliers >= o.min_inliers && !out->converged) out->converged = true;  // ran out of iterations while improving
    out->fitness_m2 = inliers > 0 ? sum.sum_r2 / inliers : 1e9;
    out->residual_rms_m = std::sqrt(out->fitness_m2);
    out->inlier_fraction = pts.empty() ? 0.0 : static_cast<double>(inliers) / pts.size();
    out->information = sum.H / std::max(out->fitness_m2, noise_m * noise_m);
    return T;
  }

  /// Point-to-plane information and residual RMS at the solution.
  void Information(const PointsL& pts, const Pose& T, ScanMatch* m) const {
    const Mat3 R = T.R();
    Mat6 H = Mat6::Zero();
    double sum_r2 = 0;
    int n = 0;
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    for (const auto& pf : pts) {
      const Vec3 p = pf.cast<double>();
      const Vec3 q = T * p;
      const pcl::PointXYZ qp(q.x(), q.y(), q.z());
      if (kdtree.nearestKSearch(qp, 1, idx, d2) < 1 || d2[0] > o.max_correspondence_m * o.max_correspondence_m) {
        continue;
      }
      const Eigen::Vector3f& nf = normals[idx[0]];
      if (nf.squaredNorm() < 0.5f) continue;
      const Vec3 nrm = nf.cast<double>();
      const double r = nrm.dot(q - map_points[idx[0]].cast<double>());
      Eigen::Matrix<double, 1, 6> J;
      J.leftCols<3>() = -nrm.transpose() * R * Skew(p);
      J.rightCols<3>() = nrm.transpose();
      H += J.transpose() * J;
      sum_r2 += r * r;
      ++n;
    }
    if (n == 0) return;
    const double sigma2 = std::max(sum_r2 / n, std::max(noise_m * noise_m, 1e-6));
    m->information = H / sigma2;
    m->residual_rms_m = std::sqrt(sum_r2 / n);
  }
};

ScanToMapMatcher::ScanToMapMatcher(const ScanMatcherOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->o = options;
}
ScanToMapMatcher::~ScanToMapMatcher() = default;
size_t ScanToMapMatcher::map_size() const { return impl_->map_points.size(); }
namespace {
std::vector<Vec3> InL1(const PointsL& points, const Pose& T_L1_Lk) {
  std::vector<Vec3> out;
  out.reserve(points.size());
  for (const auto& p : points) out.push_back(T_L1_Lk * p.cast<double>());
  return out;
}
}  // namespace
void ScanToMapMatcher::AddToMap(const PointsL& points, const Pose& T_L1_Lk) {
  CHECK(impl_->planes != nullptr) << "AddToMap needs the point-to-plane matcher after its first sweep";
  impl_->planes->Insert(InL1(points, T_L1_Lk), +1);
}
void ScanToMapMatcher::RemoveFromMap(const PointsL& points, const Pose& T_L1_Lk) {
  CHECK(impl_->planes != nullptr) << "RemoveFromMap needs the point-to-plane matcher after its first sweep";
  impl_->planes->Insert(InL1(points, T_L1_Lk), -1);
}
void ScanToMapMatcher::FreezeMap() { impl_->frozen = true; }
double ScanToMapMatcher::point_noise_m() const { return impl_->noise_m; }

ScanMatch ScanToMapMatcher::Add(int64_t stamp_ns, const PointsL& points,
                                const std::optional<Pose>& predicted) {
  Impl& m = *impl_;
  ScanMatch out;
  out.stamp_ns = stamp_ns;
  if (!m.started) {
    if (points.size() < 100) {
      out.reason = "first scan has only " + std::to_string(points.size()) + " points";
      return out;
    }
    m.noise_m = m.o.point_noise_m;
    if (m.o.kind == MatcherKind::kPointToPlane && !(m.noise_m > 0)) {
      std::vector<Vec3> pts;
      pts.reserve(points.size());
      for (const auto& p : points) pts.push_back(p.cast<double>());
      m.noise_m = PlaneVoxelMap::MeasureNoise(pts, m.o.plane_cell_m);
      if (!(m.noise_m > 0)) {
        out.reason = "first scan has too few plane cells (of " + std::to_string(m.o.plane_cell_m) +
                     " m) to measure the LiDAR's noise; set lidar.range_noise_m in the rig YAML";
        return out;
      }
    }
    // Cells large enough that a plane's in-plane spread (cell / sqrt(12))
    // is min_cell_sigmas / sqrt(12) times its thickness.
    m.o.plane_cell_m = std::max(m.o.plane_cell_m, m.o.min_cell_sigmas * m.noise_m);
    m.started = true;
    m.AddKeyframe(points, Pose());
    if (m.o.kind == MatcherKind::kPointToPlane) {
      size_t in_planes = 0;
      for (const auto& p : points) in_planes += m.planes->Find(p.cast<double>()) != nullptr;
      m.planar_share = static_cast<double>(in_planes) / points.size();
      VLOG(1) << "first sweep: point noise " << m.noise_m << " m, " << m.planar_share * 100
              << "% of its points in plane cells";
    }
    out.T_L1_Lk = Pose();
    out.converged = out.accepted = true;
    if (m.o.kind != MatcherKind::kPointToPlane) m.Information(points, Pose(), &out);
    m.last_pose = Pose();
    m.last_stamp = stamp_ns;
    return out;
  }
  if (points.size() < 100) {
    out.reason = "only " + std::to_string(points.size()) + " points after filtering";
    return out;
  }
  // Prediction: given, else constant velocity, else the last pose.
  Pose guess;
  if (predicted) {
    guess = *predicted;
  } else if (m.last_pose && m.prev_pose && m.last_stamp != m.prev_stamp) {
    const double ratio = static_cast<double>(stamp_ns - m.last_stamp) / (m.last_stamp - m.prev_stamp);
    // Constant body velocity: T_last * (T_prev^-1 T_last)^ratio (first order).
    const Pose delta = m.prev_pose->Inverse() * *m.last_pose;
    guess = *m.last_pose * Pose(ExpQuat<double>(Vec3(ratio * LogQuat<double>(delta.q))), ratio * delta.t);
  } else if (m.last_pose) {
    guess = *m.last_pose;
  }
  Eigen::Matrix4f result;
  // PCL's registrations share one interface.
  auto run_pcl = [&](auto& registration) {
    Cloud aligned;
    registration.setInputSource(ToCloud(points));
    registration.align(aligned, ToMatrix(guess));
    out.converged = registration.hasConverged();
    out.fitness_m2 = registration.getFitnessScore(m.o.max_correspondence_m);
    return registration.getFinalTransformation();
  };
  if (m.o.kind == MatcherKind::kPointToPlane) {
    result = ToMatrix(m.AlignPointToPlane(points, guess, &out));
  } else if (m.o.kind == MatcherKind::kGicp) {
    result = run_pcl(*m.gicp);
  } else {
    result = run_pcl(*m.ndt);
  }
  out.T_L1_Lk = FromMatrix(result);
  if (m.o.kind == MatcherKind::kPointToPlane && out.converged && m.first_fitness_m2 < 0) {
    m.first_fitness_m2 = out.fitness_m2;
  }
  const Vec6 jump = Minus(out.T_L1_Lk, guess);
  const double jump_deg = jump.head<3>().norm() * kDegPerRad;
  if (!out.converged) {
    out.reason = "did not converge";
  } else if (m.o.kind == MatcherKind::kPointToPlane &&
             out.inlier_fraction < m.o.min_inlier_fraction * m.planar_share) {
    out.reason = "only " + std::to_string(out.inlier_fraction * 100) + "% of the points match the map (need " +
                 std::to_string(m.o.min_inlier_fraction * m.planar_share * 100) + "%: " +
                 std::to_string(m.o.min_inlier_fraction * 100) + "% of the first sweep's " +
                 std::to_string(m.planar_share * 100) + "% in plane cells)";
  } else if (const double limit =
                 m.o.kind == MatcherKind::kPointToPlane
                     ? m.o.max_fitness_sigmas * m.o.max_fitness_sigmas *
                               std::max(m.noise_m * m.noise_m, m.first_fitness_m2) +
                           m.o.max_fitness_m2
                     : m.o.max_point_fitness_m2;
             !(out.fitness_m2 <= limit)) {
    out.reason = "fitness " + std::to_string(out.fitness_m2) + " m^2 above " + std::to_string(limit);
  } else if (jump.tail<3>().norm() > m.o.max_jump_m || jump_deg > m.o.max_jump_deg) {
    out.reason = "jumped " + std::to_string(jump.tail<3>().norm()) + " m, " + std::to_string(jump_deg) +
                 " deg from the prediction";
  } else {
    out.accepted = true;
  }
  if (!out.accepted) return out;
  if (m.o.kind != MatcherKind::kPointToPlane) m.Information(points, out.T_L1_Lk, &out);
  m.prev_pose = m.last_pose;
  m.prev_stamp = m.last_stamp;
  m.last_pose = out.T_L1_Lk;
  m.last_stamp = stamp_ns;
  if (m.frozen) return out;
  if (PastKeyframe(m.o, m.last_keyframe, out.T_L1_Lk)) {
    m.AddKeyframe(points, out.T_L1_Lk);
    out.keyframe = true;
  }
  return out;
}

}  // namespace lvicalib
