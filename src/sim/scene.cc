#include "lvicalib/sim/scene.h"

#include <cmath>

#include "lvicalib/frontend/aprilgrid_pattern.h"
#include "lvicalib/units.h"

namespace lvicalib::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-6;

/// Entry distance of a ray into an axis-aligned box seen from outside.
double HitBoxOutside(const Box& b, const Vec3& o, const Vec3& d) {
  double t0 = -kInf, t1 = kInf;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d(i)) < 1e-15) {
      if (o(i) < b.min(i) || o(i) > b.max(i)) return kInf;
      continue;
    }
    double a = (b.min(i) - o(i)) / d(i), c = (b.max(i) - o(i)) / d(i);
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  return (t0 <= t1 && t0 > kEps) ? t0 : kInf;
}

/// Exit distance of a ray from inside an axis-aligned box.
double HitBoxInside(const Box& b, const Vec3& o, const Vec3& d) {
  double t = kInf;
  for (int i = 0; i < 3; ++i) {
    if (d(i) > 1e-15) t = std::min(t, (b.max(i) - o(i)) / d(i));
    if (d(i) < -1e-15) t = std::min(t, (b.min(i) - o(i)) / d(i));
  }
  return t > kEps ? t : kInf;
}

/// A vertical cylinder of radius r around (cx, cy) between z0 and z1.
double HitCylinder(double cx, double cy, double r, double z0, double z1, const Vec3& o,
                   const Vec3& d) {
  const double ox = o.x() - cx, oy = o.y() - cy;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a < 1e-15) return kInf;
  const double b = 2.0 * (ox * d.x() + oy * d.y());
  const double c = ox * ox + oy * oy - r * r;
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0) return kInf;
  const double sq = std::sqrt(disc);
  for (double t : {(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)}) {
    if (t > kEps) {
      const double z = o.z() + t * d.z();
      if (z >= z0 && z <= z1) return t;
    }
  }
  return kInf;
}

}  // namespace

Scene::Scene(const Scenario& s) : cfg_(s.scene) {
  const BoardConfig& b = s.board;
  const double yaw = b.yaw_deg * kRadPerDeg;
  const Mat3 Rz = ExpSO3(Vec3(0, 0, yaw));
  Mat3 R_W_B;
  R_W_B.col(0) = Rz * Vec3(0, -1, 0);
  R_W_B.col(1) = Vec3(0, 0, -1);
  R_W_B.col(2) = Rz * Vec3(1, 0, 0);
  spacing_ = b.spacing_m;
  cols_ = b.cols;
  rows_ = b.rows;
  const Vec3 origin = b.center_W - 0.5 * (b.cols - 1) * b.spacing_m * R_W_B.col(0) -
                      0.5 * (b.rows - 1) * b.spacing_m * R_W_B.col(1);
  T_W_B_ = Pose(R_W_B, origin);
  x_min_ = -b.spacing_m - b.margin_m;
  x_max_ = b.cols * b.spacing_m + b.margin_m;
  y_min_ = -b.spacing_m - b.margin_m;
  y_max_ = b.rows * b.spacing_m + b.margin_m;
  if (b.IsAprilGrid()) {
    // Kalibr's frame: y up the print, z towards the rig.
    Mat3 R_W_K = R_W_B;
    R_W_K.col(1) = -R_W_B.col(1);
    R_W_K.col(2) = -R_W_B.col(2);
    tag_cols_ = b.tag_cols;
    tag_rows_ = b.tag_rows;
    tag_size_ = b.tag_size_m;
    tag_gap_ = b.tag_spacing * b.tag_size_m;
    const double pitch = tag_size_ + tag_gap_;
    const double w = tag_cols_ * pitch - tag_gap_, h = tag_rows_ * pitch - tag_gap_;
    T_W_B_ = Pose(R_W_K, b.center_W - 0.5 * w * R_W_K.col(0) - 0.5 * h * R_W_K.col(1));
    x_min_ = -tag_gap_ - b.margin_m;
    x_max_ = tag_cols_ * pitch + b.margin_m;
    y_min_ = -tag_gap_ - b.margin_m;
    y_max_ = tag_rows_ * pitch + b.margin_m;
    for (int k = 0; k < tag_cols_ * tag_rows_; ++k) tag_cells_.push_back(KalibrTag36h11Cells(k));
  }
  T_B_W_ = T_W_B_.Inverse();
  // The pole stands 3 cm behind the board centre, up to the board's lower edge.
  stand_xy_ = b.center_W + 0.03 * R_W_B.col(2);
  stand_radius_ = b.stand_radius_m;
  stand_top_z_ = (T_W_B_ * Vec3(0.5 * (x_min_ + x_max_), y_max_, 0.0)).z();
}

BoardRegion Scene::AprilGridRegionAt(double x, double y) const {
  // Shifted by one gap, each pitch starts with a gap and ends with a tag.
  const double pitch = tag_size_ + tag_gap_;
  const double xs = x + tag_gap_, ys = y + tag_gap_;
  if (xs < 0 || ys < 0) return BoardRegion::kWhite;
  const int i = static_cast<int>(std::floor(xs / pitch)), j = static_cast<int>(std::floor(ys / pitch));
  const double u = xs - i * pitch - tag_gap_, v = ys - j * pitch - tag_gap_;  // < 0: in the gap
  if (i > tag_cols_ || j > tag_rows_) return BoardRegion::kWhite;
  if (u < 0 && v < 0) return BoardRegion::kBlack;  // a corner square
  if (u < 0 || v < 0 || i == tag_cols_ || j == tag_rows_) return BoardRegion::kWhite;
  const int c = std::min(9, static_cast<int>(u / tag_size_ * 10)), r = 9 - std::min(9, static_cast<int>(v / tag_size_ * 10));
  return tag_cells_[static_cast<size_t>(j * tag_cols_ + i)][static_cast<size_t>(r * 10 + c)] ? BoardRegion::kBlack
                                                                                              : BoardRegion::kWhite;
}

std::vector<Vec3> Scene::BoardOutline() const {
  return {T_W_B_ * Vec3(x_min_, y_min_, 0), T_W_B_ * Vec3(x_max_, y_min_, 0),
          T_W_B_ * Vec3(x_max_, y_max_, 0), T_W_B_ * Vec3(x_min_, y_max_, 0)};
}

double Scene::Cast(const Vec3& o, const Vec3& d, SurfaceKind* kind) const {
  double best = HitBoxInside(cfg_.room, o, d);
  SurfaceKind k = std::isfinite(best) ? SurfaceKind::kRoom : SurfaceKind::kNone;
  for (const Box& b : cfg_.boxes) {
    const double t = HitBoxOutside(b, o, d);
    if (t < best) {
      best = t;
      k = SurfaceKind::kBox;
    }
  }
  for (const Pillar& p : cfg_.pillars) {
    const double t = HitCylinder(p.x, p.y, p.radius, cfg_.room.min.z(), cfg_.room.max.z(), o, d);
    if (t < best) {
      best = t;
      k = SurfaceKind::kPillar;
    }
  }
  if (stand_radius_ > 0) {
    const double t = HitCylinder(stand_xy_.x(), stand_xy_.y(), stand_radius_, cfg_.room.min.z(),
                                 stand_top_z_, o, d);
    if (t < best) {
      best = t;
      k = SurfaceKind::kStand;
    }
  }
  // Board rectangle: z_B = 0.
  const Vec3 o_B = T_B_W_ * o;
  const Vec3 d_B = T_B_W_.q * d;
  if (std::abs(d_B.z()) > 1e-12) {
    const double t = -o_B.z() / d_B.z();
    if (t > kEps && t < best) {
      const double x = o_B.x() + t * d_B.x(), y = o_B.y() + t * d_B.y();
      if (x >= x_min_ && x <= x_max_ && y >= y_min_ && y <= y_max_) {
        best = t;
        k = SurfaceKind::kBoard;
      }
    }
  }
  if (kind) *kind = k;
  return best;
}

}  // namespace lvicalib::sim
