#include "factors/imu_preintegration.h"

#include <algorithm>

#include "lvicalib/imu_integration.h"

namespace lvicalib {

StatusOr<ImuPreintegration> ImuPreintegration::Create(const std::vector<ImuSample>& s, int64_t t_i, int64_t t_j,
                                                      const Vec3& b_g0, const Vec3& b_a0,
                                                      const ImuNoiseDensities& noise) {
  if (t_j <= t_i) return Status::Error("preintegration over an empty span");
  if (s.size() < 2 || s.front().t_ns > t_i || s.back().t_ns < t_j) {
    return Status::Error("the IMU samples do not cover [" + std::to_string(t_i) + ", " + std::to_string(t_j) +
                         "] ns");
  }
  ImuPreintegration p;
  p.noise_ = noise;
  auto it = std::upper_bound(s.begin(), s.end(), t_i, [](int64_t t, const ImuSample& x) { return t < x.t_ns; });
  // it: first sample after t_i; it - 1 at or before it.
  p.samples_.push_back(InterpolateImu(*(it - 1), *it, t_i));
  for (; it != s.end() && it->t_ns < t_j; ++it) {
    if (it->t_ns > t_i) p.samples_.push_back(*it);
  }
  const ImuSample& before = p.samples_.back();
  const ImuSample& after = it != s.end() ? *it : s.back();
  p.samples_.push_back(after.t_ns == t_j ? after : InterpolateImu(before, after, t_j));
  p.Reintegrate(b_g0, b_a0);
  return p;
}

void ImuPreintegration::Reintegrate(const Vec3& b_g0, const Vec3& b_a0) {
  b_g0_ = b_g0;
  b_a0_ = b_a0;
  Integrate();
}

void ImuPreintegration::Integrate() {
  dR_ = Quat::Identity();
  dv_.setZero();
  dp_.setZero();
  dR_dbg_.setZero();
  dv_dbg_.setZero();
  dv_dba_.setZero();
  dp_dbg_.setZero();
  dp_dba_.setZero();
  cov_.setZero();
  dt_ = 0;
  for (size_t k = 0; k + 1 < samples_.size(); ++k) {
    const ImuSample& a0 = samples_[k];
    const ImuSample& a1 = samples_[k + 1];
    const double dt = NsToSeconds(a1.t_ns - a0.t_ns);
    if (dt <= 0) continue;
    // The step of IntegrateImu (imu_integration.h): rotation with Magnus'
    // commutator term, specific force rotated at both ends (trapezoid).
    const Vec3 w_a = a0.omega_I - b_g0_, w_b = a1.omega_I - b_g0_;
    const Vec3 f_a = a0.accel_I - b_a0_, f_b = a1.accel_I - b_a0_;
    const Vec3 theta = MagnusRotationStep(w_a, w_b, dt);
    const Quat step = ExpQuat<double>(theta);
    const Mat3 R0 = dR_.toRotationMatrix();
    const Quat dR1 = (dR_ * step).normalized();
    const Vec3 acc0 = R0 * f_a, acc1 = dR1.toRotationMatrix() * f_b;
    // Covariance and bias Jacobians to first order, at the step's midpoint.
    const Vec3 a = 0.5 * (f_a + f_b);
    const Mat3 R = (dR_ * ExpQuat<double>(Vec3(0.5 * theta))).toRotationMatrix();
    const Mat3 Ra_x = R * Skew(a);
    const Mat3 step_R = step.toRotationMatrix();
    const Mat3 Jr = RightJacobianSO3(theta);
    Mat9 A = Mat9::Identity();
    A.block<3, 3>(0, 0) = step_R.transpose();
    A.block<3, 3>(3, 0) = -Ra_x * dt;
    A.block<3, 3>(6, 0) = -0.5 * Ra_x * dt * dt;
    A.block<3, 3>(6, 3) = Mat3::Identity() * dt;
    Eigen::Matrix<double, 9, 3> Bg = Eigen::Matrix<double, 9, 3>::Zero(), Ba = Eigen::Matrix<double, 9, 3>::Zero();
    Bg.block<3, 3>(0, 0) = Jr * dt;
    Ba.block<3, 3>(3, 0) = R * dt;
    Ba.block<3, 3>(6, 0) = 0.5 * R * dt * dt;
    cov_ = A * cov_ * A.transpose() + Bg * Bg.transpose() * (noise_.gyro * noise_.gyro / dt) +
           Ba * Ba.transpose() * (noise_.accel * noise_.accel / dt);
    // Within a step, continuous white noise puts sigma^2 dt^3 / 3 on the
    // position, of which the one-sample model above carries dt^3 / 4: the
    // rest keeps a single-step span (nodes closer than one IMU sample, as on a
    // 100 Hz IMU) from a rank-6 covariance, and is dt^2 / (4 T^2) of the
    // position variance over a span T of many steps.
    cov_.block<3, 3>(6, 6) += Mat3::Identity() * (noise_.accel * noise_.accel * dt * dt * dt / 12.0);
    dp_dba_ += dv_dba_ * dt - 0.5 * R * dt * dt;
    dp_dbg_ += dv_dbg_ * dt - 0.5 * Ra_x * dR_dbg_ * dt * dt;
    dv_dba_ -= R * dt;
    dv_dbg_ -= Ra_x * dR_dbg_ * dt;
    dR_dbg_ = step_R.transpose() * dR_dbg_ - Jr * dt;
    // Deltas.
    dp_ += dv_ * dt + (2.0 * acc0 + acc1) * (dt * dt / 6.0);
    dv_ += 0.5 * (acc0 + acc1) * dt;
    dR_ = dR1;
    dt_ += dt;
  }
  cov_ = (0.5 * (cov_ + cov_.transpose())).eval();  // eval: the transpose aliases cov_
}

Quat ImuPreintegration::DeltaR(const Vec3& b_g) const {
  return (dR_ * ExpQuat<double>(Vec3(dR_dbg_ * (b_g - b_g0_)))).normalized();
}
Vec3 ImuPreintegration::DeltaV(const Vec3& b_g, const Vec3& b_a) const {
  return dv_ + dv_dbg_ * (b_g - b_g0_) + dv_dba_ * (b_a - b_a0_);
}
Vec3 ImuPreintegration::DeltaP(const Vec3& b_g, const Vec3& b_a) const {
  return dp_ + dp_dbg_ * (b_g - b_g0_) + dp_dba_ * (b_a - b_a0_);
}

}  // namespace lvicalib
