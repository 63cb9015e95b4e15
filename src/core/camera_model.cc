#include "lvicalib/camera_model.h"

#include <cmath>

#include <Eigen/LU>

namespace lvicalib {

std::string DistortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return "none";
    case DistortionModel::kRadTan:
      return "radtan";
    case DistortionModel::kEquidistant:
      return "equidistant";
  }
  return "?";
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& m, Eigen::Matrix2d* J) const {
  const double x = m.x(), y = m.y();
  const auto& c = k_.coeffs;
  switch (k_.distortion) {
    case DistortionModel::kNone:
      if (J) J->setIdentity();
      return m;
    case DistortionModel::kRadTan: {
      const double k1 = c[0], k2 = c[1], p1 = c[2], p2 = c[3];
      const double r2 = x * x + y * y;
      const double k3 = k_.radtan_k3;
      const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
      const Eigen::Vector2d d(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                              y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
      if (J) {
        const double d_radial_d_r2 = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
        (*J)(0, 0) = radial + 2.0 * x * x * d_radial_d_r2 + 2.0 * p1 * y + 6.0 * p2 * x;
        (*J)(0, 1) = 2.0 * x * y * d_radial_d_r2 + 2.0 * p1 * x + 2.0 * p2 * y;
        (*J)(1, 0) = 2.0 * x * y * d_radial_d_r2 + 2.0 * p1 * x + 2.0 * p2 * y;
        (*J)(1, 1) = radial + 2.0 * y * y * d_radial_d_r2 + 6.0 * p1 * y + 2.0 * p2 * x;
      }
      return d;
    }
    case DistortionModel::kEquidistant: {
      const double r = std::sqrt(x * x + y * y);
      if (r < 1e-12) {
        if (J) J->setIdentity();
        return m;
      }
      const double th = std::atan(r);
      const double th2 = th * th;
      const double poly = 1.0 + th2 * (c[0] + th2 * (c[1] + th2 * (c[2] + th2 * c[3])));
      const double thd = th * poly;
      const double s = thd / r;
      if (J) {
        const double d_thd_d_th =
            1.0 + th2 * (3.0 * c[0] + th2 * (5.0 * c[1] + th2 * (7.0 * c[2] + th2 * 9.0 * c[3])));
        const double d_th_d_r = 1.0 / (1.0 + r * r);
        const double d_s_d_r = (d_thd_d_th * d_th_d_r * r - thd) / (r * r);
        const Eigen::Vector2d d_r_d_m(x / r, y / r);
        *J = s * Eigen::Matrix2d::Identity() + m * (d_s_d_r * d_r_d_m.transpose());
      }
      return s * m;
    }
  }
  return m;
}

bool CameraModel::Undistort(const Eigen::Vector2d& d, Eigen::Vector2d* m) const {
  if (k_.distortion == DistortionModel::kNone) {
    *m = d;
    return true;
  }
  Eigen::Vector2d x = d;
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d r = Distort(x, &J) - d;
    if (r.squaredNorm() < 1e-26) {
      *m = x;
      return true;
    }
    x -= J.partialPivLu().solve(r);
    if (!x.allFinite()) return false;
  }
  *m = x;
  return (Distort(x) - d).norm() < 1e-10;
}

bool CameraModel::Project(const Eigen::Vector3d& p, Eigen::Vector2d* uv,
                          Eigen::Matrix<double, 2, 3>* J_uv_p) const {
  if (!(p.z() > 0.0)) return false;
  const double iz = 1.0 / p.z();
  const Eigen::Vector2d m(p.x() * iz, p.y() * iz);
  Eigen::Matrix2d J_d_m;
  const Eigen::Vector2d d = Distort(m, J_uv_p ? &J_d_m : nullptr);
  *uv = Eigen::Vector2d(k_.fu * d.x() + k_.cu, k_.fv * d.y() + k_.cv);
  if (J_uv_p) {
    Eigen::Matrix<double, 2, 3> J_m_p;
    J_m_p << iz, 0.0, -p.x() * iz * iz, 0.0, iz, -p.y() * iz * iz;
    const Eigen::Matrix2d F = Eigen::Vector2d(k_.fu, k_.fv).asDiagonal();
    *J_uv_p = F * J_d_m * J_m_p;
  }
  return true;
}

bool CameraModel::Unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* ray) const {
  const Eigen::Vector2d d((uv.x() - k_.cu) / k_.fu, (uv.y() - k_.cv) / k_.fv);
  Eigen::Vector2d m;
  if (!Undistort(d, &m)) return false;
  *ray = Eigen::Vector3d(m.x(), m.y(), 1.0);
  return true;
}

}  // namespace lvicalib
