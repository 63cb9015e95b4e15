#include "lvicalib/frontend/board_pose.h"

#include <cmath>

#include <Eigen/Dense>

namespace lvicalib {
namespace {

/// Sum of squared reprojection errors; false if a point is behind the camera.
bool Cost(const CameraModel& cam, const Pose& T, const std::vector<Vec3>& X,
          const std::vector<Eigen::Vector2d>& z, double* cost) {
  *cost = 0;
  for (size_t i = 0; i < X.size(); ++i) {
    Eigen::Vector2d uv;
    if (!cam.Project(T * X[i], &uv)) return false;
    *cost += (uv - z[i]).squaredNorm();
  }
  return true;
}

}  // namespace

StatusOr<BoardPose> SolveBoardPose(const CameraModel& cam, const std::vector<Vec3>& X,
                                   const std::vector<Eigen::Vector2d>& z) {
  const size_t n = X.size();
  if (n < 4 || z.size() != n) {
    return Status::Error("a board pose needs at least 4 corners, got " + std::to_string(n));
  }
  // Homography from board (x, y) to undistorted normalised coordinates.
  std::vector<Eigen::Vector2d> m(n);
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d ray;
    if (!cam.Unproject(z[i], &ray)) return Status::Error("a corner could not be undistorted");
    m[i] = ray.head<2>();
  }
  // Normalise both point sets (Hartley) for a well-conditioned DLT.
  auto normaliser = [](const std::vector<Eigen::Vector2d>& p) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& q : p) c += q;
    c /= p.size();
    double s = 0;
    for (const auto& q : p) s += (q - c).norm();
    s = std::sqrt(2.0) * p.size() / std::max(s, 1e-12);
    Eigen::Matrix3d N;
    N << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
    return N;
  };
  std::vector<Eigen::Vector2d> xb(n);
  for (size_t i = 0; i < n; ++i) xb[i] = X[i].head<2>();
  const Eigen::Matrix3d Na = normaliser(xb), Nb = normaliser(m);
  Eigen::MatrixXd A(2 * n, 9);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d a = Na * Eigen::Vector3d(xb[i].x(), xb[i].y(), 1.0);
    const Eigen::Vector3d b = Nb * Eigen::Vector3d(m[i].x(), m[i].y(), 1.0);
    A.row(2 * i) << 0, 0, 0, -b.z() * a.transpose(), b.y() * a.transpose();
    A.row(2 * i + 1) << b.z() * a.transpose(), 0, 0, 0, -b.x() * a.transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Eigen::Matrix3d H = Nb.inverse() * Hn * Na;
  // H ~ [r1 r2 t]; fix the scale and the sign (board in front of the camera).
  double lambda = 2.0 / (H.col(0).norm() + H.col(1).norm());
  if (!std::isfinite(lambda)) return Status::Error("degenerate corner layout (homography)");
  if (H(2, 2) * lambda < 0) lambda = -lambda;
  Eigen::Matrix3d R0;
  R0.col(0) = lambda * H.col(0);
  R0.col(1) = lambda * H.col(1);
  R0.col(2) = R0.col(0).cross(R0.col(1));
  Pose T(NearestRotation(R0), lambda * H.col(2));

  // Levenberg-Marquardt on the pixel error.
  double cost;
  if (!Cost(cam, T, X, z, &cost)) return Status::Error("initial board pose is behind the camera");
  double mu = 1e-3;
  BoardPose out;
  Eigen::Matrix<double, 6, 6> JtJ;
  for (int it = 0; it < 50; ++it) {
    JtJ.setZero();
    Vec6 Jtr = Vec6::Zero();
    const Mat3 Rc = T.R();
    for (size_t i = 0; i < n; ++i) {
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J_uv_p;
      cam.Project(T * X[i], &uv, &J_uv_p);
      Eigen::Matrix<double, 2, 6> J;
      J.leftCols<3>() = -J_uv_p * Rc * Skew(X[i]);
      J.rightCols<3>() = J_uv_p;
      JtJ += J.transpose() * J;
      Jtr += J.transpose() * (uv - z[i]);
    }
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Mat6 Ad = JtJ;
      Ad.diagonal() *= (1.0 + mu);
      const Eigen::LDLT<Mat6> ldlt(Ad);
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
        mu *= 10;
        continue;
      }
      const Vec6 delta = -ldlt.solve(Jtr);
      const Pose candidate = Plus(T, delta);
      double c2;
      if (Cost(cam, candidate, X, z, &c2) && c2 < cost) {
        const double rel = (cost - c2) / std::max(cost, 1e-30);
        T = candidate;
        cost = c2;
        mu = std::max(mu * 0.3, 1e-9);
        improved = true;
        out.iterations = it + 1;
        if (rel < 1e-12 || delta.norm() < 1e-12) it = 50;
      } else {
        mu *= 10;
      }
    }
    if (!improved) break;
  }
  out.T_C_B = T;
  out.rms_px = std::sqrt(cost / n);
  const double dof = std::max<double>(1.0, 2.0 * n - 6.0);
  // The covariance needs J^T J invertible: six independent directions in the
  // corners' Jacobian (no degenerate view, no non-finite corner).
  const Eigen::LDLT<Mat6> jtj(JtJ);
  if (jtj.info() != Eigen::Success || !jtj.isPositive() || !(jtj.vectorD().minCoeff() > 0)) {
    return Status::Error("the board pose's normal equations are singular (a degenerate view of the corners)");
  }
  out.covariance = (cost / dof) * jtj.solve(Mat6::Identity());
  out.covariance = (0.5 * (out.covariance + out.covariance.transpose())).eval();  // eval: aliasing
  if (!out.covariance.allFinite()) return Status::Error("the board pose's covariance is not finite");
  return out;
}

}  // namespace lvicalib
