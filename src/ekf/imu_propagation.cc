#include "lvicalib/ekf/imu_propagation.h"

namespace lvicalib {

void PropagateImu(const ImuSample& a, const ImuSample& b, const Vec3& g_W, const ImuNoise& n,
                  ImuState* s, Mat15* Phi, Mat15* Q) {
  const double dt = NsToSeconds(b.t_ns - a.t_ns);
  const Mat3 R = s->nav.T_W_I.R();
  const Vec3 w = 0.5 * (a.omega_I + b.omega_I) - s->b_g;
  const Vec3 f = 0.5 * (a.accel_I + b.accel_I) - s->b_a;
  const Vec3 wdt = w * dt;
  Phi->setIdentity();
  Phi->block<3, 3>(0, 0) = ExpSO3(wdt).transpose();
  Phi->block<3, 3>(0, 9) = -RightJacobianSO3(wdt) * dt;
  const Mat3 Rf = R * Skew(f);
  Phi->block<3, 3>(3, 0) = -0.5 * dt * dt * Rf;
  Phi->block<3, 3>(3, 6) = Mat3::Identity() * dt;
  Phi->block<3, 3>(3, 12) = -0.5 * dt * dt * R;
  Phi->block<3, 3>(6, 0) = -dt * Rf;
  Phi->block<3, 3>(6, 12) = -dt * R;
  Q->setZero();
  Q->block<3, 3>(0, 0).diagonal().setConstant(n.gyroscope_noise_density * n.gyroscope_noise_density * dt);
  Q->block<3, 3>(6, 6).diagonal().setConstant(n.accelerometer_noise_density * n.accelerometer_noise_density * dt);
  Q->block<3, 3>(9, 9).diagonal().setConstant(n.gyroscope_random_walk * n.gyroscope_random_walk * dt);
  Q->block<3, 3>(12, 12).diagonal().setConstant(n.accelerometer_random_walk * n.accelerometer_random_walk * dt);
  s->nav = IntegrateImu(s->nav, a, b, g_W, s->b_g, s->b_a);
}

}  // namespace lvicalib
