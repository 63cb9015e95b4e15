// SO(3) and SE(3) for the whole project: Exp, Log, Plus, Minus, Jacobians.
//
// Conventions (DESIGN.md section 2, STYLE.md section 1):
//  - Rotations are perturbed on the RIGHT with a FULL-angle rotation vector:
//      R = R_hat * Exp(dtheta).
//  - Quaternions are Hamilton; Eigen stores them (x, y, z, w).
//  - A pose T_A_B maps points from B to A: p_A = R_A_B * p_B + t_A_B.
//  - The tangent of a pose is ordered [rotation(3); translation(3)].
//  - Plus/Minus on poses are those of the product SO(3) x R^3:
//      Plus(T, [dtheta; dt]) = (R * Exp(dtheta), t + dt)
//      Minus(T_a, T_b)       = [Log(R_b^T R_a); t_a - t_b],
//    so Plus(T_b, Minus(T_a, T_b)) == T_a. This is the space every residual,
//    Jacobian and covariance of the project lives in. The true SE(3)
//    exponential (ExpSE3/LogSE3, with the coupled V matrix) is provided too,
//    for trajectory interpolation by screw motion and for tests; it is not the
//    perturbation used by the estimators.
//  - Roll/pitch/yaw: R = Rz(yaw) * Ry(pitch) * Rx(roll), i.e. intrinsic
//    z-y'-x'' (equivalently extrinsic x, then y, then z about fixed axes);
//    angles in radians. Pitch is in [-pi/2, pi/2].
//
// The scalar functions are templates so that Ceres' Jets can flow through
// them (the project's quaternion manifold is an AutoDiffManifold on these).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace lvicalib {

using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Quat = Eigen::Quaterniond;

/// Below this squared angle (rad^2) the closed forms switch to Taylor series.
/// Chosen so that the truncation error of the series is under 1e-16.
constexpr double kSmallAngleSq = 1e-10;

/// [v]x, the matrix with Skew(a) * b == a.cross(b).
template <typename T>
Eigen::Matrix<T, 3, 3> Skew(const Eigen::Matrix<T, 3, 1>& v) {
  Eigen::Matrix<T, 3, 3> S;
  // clang-format off
  S << T(0), -v.z(),  v.y(),
       v.z(),  T(0), -v.x(),
      -v.y(),  v.x(),  T(0);
  // clang-format on
  return S;
}

/// Exp: so(3) -> SO(3) as a unit quaternion. theta = |w| is the full angle.
template <typename T>
Eigen::Quaternion<T> ExpQuat(const Eigen::Matrix<T, 3, 1>& w) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = w.squaredNorm();
  T real, scale;  // q = [real; scale * w]
  if (theta_sq < T(kSmallAngleSq)) {
    // cos(theta/2) and sin(theta/2)/theta to second order in theta.
    real = T(1) - theta_sq / T(8);
    scale = T(0.5) - theta_sq / T(48);
  } else {
    const T theta = sqrt(theta_sq);
    real = cos(theta / T(2));
    scale = sin(theta / T(2)) / theta;
  }
  return Eigen::Quaternion<T>(real, scale * w.x(), scale * w.y(), scale * w.z());
}

/// Log: SO(3) -> so(3), the rotation vector of angle in [0, pi]. Robust at 0
/// and at pi (atan2 on the quaternion; q and -q give the same result).
template <typename T>
Eigen::Matrix<T, 3, 1> LogQuat(const Eigen::Quaternion<T>& q_in) {
  using std::atan2;
  using std::sqrt;
  Eigen::Quaternion<T> q = q_in;
  if (q.w() < T(0)) {
    q.coeffs() = -q.coeffs();
  }
  const Eigen::Matrix<T, 3, 1> v = q.vec();
  const T v_sq = v.squaredNorm();
  const T w = q.w();
  if (v_sq < T(kSmallAngleSq) * T(0.25)) {
    // theta = 2 atan(|v| / w) ~= 2 |v| / w (1 - |v|^2 / (3 w^2)), |q| = 1 assumed.
    return (T(2) / w - T(2) * v_sq / (T(3) * w * w * w)) * v;
  }
  const T v_norm = sqrt(v_sq);
  const T theta = T(2) * atan2(v_norm, w);
  return (theta / v_norm) * v;
}

/// Exp as a rotation matrix (Rodrigues).
inline Mat3 ExpSO3(const Vec3& w) { return ExpQuat(w).toRotationMatrix(); }

/// Log of a rotation matrix. R must be orthonormal (it is converted to a
/// quaternion first, which is robust near pi).
inline Vec3 LogSO3(const Mat3& R) { return LogQuat(Quat(R)); }

/// Right Jacobian of SO(3): Exp(w + dw) ~= Exp(w) * Exp(Jr(w) dw).
///   Jr(w) = I - (1 - cos t)/t^2 [w]x + (t - sin t)/t^3 [w]x^2,  t = |w|.
inline Mat3 RightJacobianSO3(const Vec3& w) {
  const double t_sq = w.squaredNorm();
  const Mat3 W = Skew(w);
  if (t_sq < kSmallAngleSq) {
    return Mat3::Identity() - 0.5 * W + (1.0 / 6.0) * W * W;
  }
  const double t = std::sqrt(t_sq);
  return Mat3::Identity() - (1.0 - std::cos(t)) / t_sq * W + (t - std::sin(t)) / (t_sq * t) * W * W;
}

/// Inverse of the right Jacobian: Log(Exp(w) * Exp(dw)) ~= w + Jr^-1(w) dw.
///   Jr^-1(w) = I + 1/2 [w]x + (1/t^2 - (1 + cos t)/(2 t sin t)) [w]x^2.
/// Singular at t = 2 pi; fine for t in [0, pi] as Log returns.
inline Mat3 RightJacobianInverseSO3(const Vec3& w) {
  const double t_sq = w.squaredNorm();
  const Mat3 W = Skew(w);
  if (t_sq < kSmallAngleSq) {
    return Mat3::Identity() + 0.5 * W + (1.0 / 12.0) * W * W;
  }
  const double t = std::sqrt(t_sq);
  return Mat3::Identity() + 0.5 * W +
         (1.0 / t_sq - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t))) * W * W;
}

/// Left Jacobian: Exp(w + dw) ~= Exp(Jl(w) dw) * Exp(w); Jl(w) = Jr(-w) = Jr(w)^T.
inline Mat3 LeftJacobianSO3(const Vec3& w) { return RightJacobianSO3(-w); }
inline Mat3 LeftJacobianInverseSO3(const Vec3& w) { return RightJacobianInverseSO3(-w); }

/// A rigid transform T_A_B: p_A = q * p_B + t. Storage: unit quaternion
/// (Hamilton, Eigen x,y,z,w) and translation in metres.
struct Pose {
  Quat q = Quat::Identity();
  Vec3 t = Vec3::Zero();

  Pose() = default;
  Pose(const Quat& q_in, const Vec3& t_in) : q(q_in.normalized()), t(t_in) {}
  Pose(const Mat3& R, const Vec3& t_in) : q(Quat(R).normalized()), t(t_in) {}

  static Pose Identity() { return Pose(); }
  /// From a 4x4 homogeneous matrix [R t; 0 0 0 1]; R is re-orthonormalised.
  static Pose FromMatrix(const Eigen::Matrix4d& M) {
    return Pose(Mat3(M.topLeftCorner<3, 3>()), Vec3(M.topRightCorner<3, 1>()));
  }

  Mat3 R() const { return q.toRotationMatrix(); }
  Eigen::Matrix4d Matrix() const {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.topLeftCorner<3, 3>() = R();
    M.topRightCorner<3, 1>() = t;
    return M;
  }
  Pose Inverse() const {
    const Quat q_inv = q.conjugate();
    return Pose(q_inv, -(q_inv * t));
  }
  /// T_A_C = T_A_B * T_B_C.
  Pose operator*(const Pose& other) const { return Pose(q * other.q, q * other.t + t); }
  /// p_A = T_A_B * p_B.
  Vec3 operator*(const Vec3& p) const { return q * p + t; }
};

/// Box-plus on SO(3) x R^3: (R Exp(d.head<3>()), t + d.tail<3>()).
inline Pose Plus(const Pose& T, const Vec6& d) {
  return Pose(T.q * ExpQuat<double>(d.head<3>()), T.t + d.tail<3>());
}

/// Box-minus on SO(3) x R^3: [Log(R_b^T R_a); t_a - t_b].
inline Vec6 Minus(const Pose& T_a, const Pose& T_b) {
  Vec6 d;
  d.head<3>() = LogQuat<double>(T_b.q.conjugate() * T_a.q);
  d.tail<3>() = T_a.t - T_b.t;
  return d;
}

/// Rotation-only box-plus and box-minus (right perturbation).
inline Quat Plus(const Quat& q, const Vec3& d) { return (q * ExpQuat<double>(d)).normalized(); }
inline Vec3 Minus(const Quat& q_a, const Quat& q_b) { return LogQuat<double>(q_b.conjugate() * q_a); }

/// Angle in radians between two rotations, |Log(R_a^T R_b)|.
inline double AngleBetween(const Quat& q_a, const Quat& q_b) {
  return LogQuat<double>(q_a.conjugate() * q_b).norm();
}

/// The true SE(3) exponential with tangent [phi; rho]:
///   R = Exp(phi), t = Jl(phi) rho.
inline Pose ExpSE3(const Vec6& xi) {
  const Vec3 phi = xi.head<3>();
  return Pose(ExpQuat<double>(phi), LeftJacobianSO3(phi) * xi.tail<3>());
}

/// Inverse of ExpSE3: phi = Log(R), rho = Jl^-1(phi) t.
inline Vec6 LogSE3(const Pose& T) {
  Vec6 xi;
  xi.head<3>() = LogQuat<double>(T.q);
  xi.tail<3>() = LeftJacobianInverseSO3(xi.head<3>()) * T.t;
  return xi;
}

/// Quaternion from coefficients in Eigen's storage order (x, y, z, w).
inline Quat QuatFromXyzw(double x, double y, double z, double w) {
  return Quat(w, x, y, z).normalized();
}
/// Coefficients in (x, y, z, w) order.
inline Eigen::Vector4d QuatToXyzw(const Quat& q) { return q.coeffs(); }

/// R = Rz(yaw) * Ry(pitch) * Rx(roll), angles in radians.
inline Mat3 RotationFromRpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

/// Inverse of RotationFromRpy: [roll, pitch, yaw] in radians, pitch in
/// [-pi/2, pi/2]. At gimbal lock (|pitch| = pi/2) roll is set to 0 and the
/// whole rotation about z goes into yaw.
inline Vec3 RpyFromRotation(const Mat3& R) {
  const double sp = -R(2, 0);
  if (std::abs(sp) > 1.0 - 1e-12) {
    const double pitch = std::copysign(M_PI / 2.0, sp);
    // With roll = 0: R(0,1) = -sin(yaw), R(1,1) = cos(yaw) for either sign of pitch.
    const double yaw = std::atan2(-R(0, 1), R(1, 1));
    return Vec3(0.0, pitch, yaw);
  }
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double pitch = std::asin(std::clamp(sp, -1.0, 1.0));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Vec3(roll, pitch, yaw);
}

/// The rotation nearest to M in the Frobenius norm, U V^T of M's SVD with
/// the sign fixed so that det = +1. With M = sum_i a_i b_i^T it is Kabsch's
/// solution of min sum |a_i - R b_i|^2.
inline Mat3 NearestRotation(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 U = svd.matrixU();
  if ((U * svd.matrixV().transpose()).determinant() < 0) U.col(2) = -U.col(2);
  return U * svd.matrixV().transpose();
}

/// Interpolation on SO(3) x R^3: alpha = 0 gives a, alpha = 1 gives b;
/// R = R_a Exp(alpha Log(R_a^T R_b)) (constant angular velocity), t linear.
inline Pose Interpolate(const Pose& a, const Pose& b, double alpha) {
  const Vec3 w = LogQuat<double>(a.q.conjugate() * b.q);
  return Pose(a.q * ExpQuat<double>(Vec3(alpha * w)), a.t + alpha * (b.t - a.t));
}

/// Interpolation in time between two stamped poses (nanoseconds). Outside
/// [t_a_ns, t_b_ns] this extrapolates with the same constant rates.
inline Pose InterpolateAt(int64_t t_a_ns,
                          const Pose& a,
                          int64_t t_b_ns,
                          const Pose& b,
                          int64_t t_ns) {
  if (t_b_ns == t_a_ns) {
    return a;
  }
  const double alpha =
      static_cast<double>(t_ns - t_a_ns) / static_cast<double>(t_b_ns - t_a_ns);
  return Interpolate(a, b, alpha);
}

}  // namespace lvicalib
