// On-manifold IMU preintegration between two nodes (Forster, Carlone,
// Dellaert, Scaramuzza, "On-Manifold Preintegration for Real-Time
// Visual-Inertial Odometry", T-RO 2017; equations cited as F(n)).
//
// From t_i to t_j, with the biases held at the linearization point
// (b_g0, b_a0), per step between samples a and b (dt), bias-corrected rates
// w_a, w_b and specific forces f_a, f_b (the step of IntegrateImu, so that
// the factor and the EKF's propagation agree; F(35) is its first-order
// form, whose velocity drifts by 1/2 w x f dt per second, measured 8 mm/s
// over 0.66 s at 400 Hz and 1 rad/s):
//   theta = (w_a + w_b) dt / 2 + (w_a x w_b) dt^2 / 12
//   dR_{k+1} = dR_k Exp(theta)
//   a0 = dR_k f_a, a1 = dR_{k+1} f_b
//   dv_{k+1} = dv_k + (a0 + a1) dt / 2
//   dp_{k+1} = dp_k + dv_k dt + (2 a0 + a1) dt^2 / 6
// Covariance of [dphi, dv, dp] (9x9), F(62)-(63), with w = theta / dt,
// a = (f_a + f_b) / 2 and dR at the step's middle:
//   Sigma <- A Sigma A^T + B_g (s_g^2/dt) B_g^T + B_a (s_a^2/dt) B_a^T,
//   A = [ Exp(w dt)^T          0      0 ]      B_g = [ Jr(w dt) dt ]  B_a = [ 0           ]
//       [ -dR [a]x dt          I      0 ]            [ 0           ]        [ dR dt       ]
//       [ -1/2 dR [a]x dt^2    I dt   I ]            [ 0           ]        [ 1/2 dR dt^2 ]
// with s_g, s_a the Kalibr noise densities (continuous, /sqrt(Hz)).
// Bias Jacobians, F(Appendix B):
//   dR/dbg <- Exp(w dt)^T dR/dbg - Jr(w dt) dt
//   dv/dbg <- dv/dbg - dR [a]x dR/dbg dt,       dv/dba <- dv/dba - dR dt
//   dp/dbg <- dp/dbg + dv/dbg dt - 1/2 dR [a]x dR/dbg dt^2,
//   dp/dba <- dp/dba + dv/dba dt - 1/2 dR dt^2
// (each right-hand side with the values before the step).
// First-order bias correction F(44): dR(b) = dR Exp(dR/dbg dbg),
// dv(b) = dv + dv/dbg dbg + dv/dba dba, dp likewise, dbg = b_g - b_g0.
#pragma once

#include <vector>

#include "lvicalib/lie.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

using Mat9 = Eigen::Matrix<double, 9, 9>;

struct ImuNoiseDensities {
  double gyro = 0, accel = 0;            ///< white noise, rad/s/sqrt(Hz), m/s^2/sqrt(Hz)
  double gyro_walk = 0, accel_walk = 0;  ///< bias random walks, rad/s^2/sqrt(Hz), m/s^3/sqrt(Hz)
};

class ImuPreintegration {
 public:
  /// Integrates the samples over [t_i_ns, t_j_ns] (samples interpolated
  /// linearly at both ends). Fails when the samples do not cover the span
  /// or it is empty.
  static StatusOr<ImuPreintegration> Create(const std::vector<ImuSample>& samples, int64_t t_i_ns, int64_t t_j_ns,
                                            const Vec3& b_g0, const Vec3& b_a0, const ImuNoiseDensities& noise);

  /// Re-integrates at new linearization biases (when the estimate has moved
  /// too far for the first-order correction).
  void Reintegrate(const Vec3& b_g0, const Vec3& b_a0);

  double dt() const { return dt_; }
  const Vec3& b_g0() const { return b_g0_; }
  const Vec3& b_a0() const { return b_a0_; }
  const Mat9& covariance() const { return cov_; }
  const ImuNoiseDensities& noise() const { return noise_; }

  /// The bias-corrected deltas at biases (b_g, b_a).
  Quat DeltaR(const Vec3& b_g) const;
  Vec3 DeltaV(const Vec3& b_g, const Vec3& b_a) const;
  Vec3 DeltaP(const Vec3& b_g, const Vec3& b_a) const;

  const Mat3& dR_dbg() const { return dR_dbg_; }
  const Mat3& dv_dbg() const { return dv_dbg_; }
  const Mat3& dv_dba() const { return dv_dba_; }
  const Mat3& dp_dbg() const { return dp_dbg_; }
  const Mat3& dp_dba() const { return dp_dba_; }

 private:
  ImuPreintegration() = default;
  void Integrate();

  std::vector<ImuSample> samples_;  // the span, with the end samples interpolated
  ImuNoiseDensities noise_;
  Vec3 b_g0_ = Vec3::Zero(), b_a0_ = Vec3::Zero();
  double dt_ = 0;
  Quat dR_ = Quat::Identity();
  Vec3 dv_ = Vec3::Zero(), dp_ = Vec3::Zero();
  Mat3 dR_dbg_, dv_dbg_, dv_dba_, dp_dbg_, dp_dba_;
  Mat9 cov_;
};

}  // namespace lvicalib
