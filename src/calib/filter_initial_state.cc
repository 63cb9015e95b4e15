#include "filter_initial_state.h"

#include "lvicalib/imu_integration.h"
#include "lvicalib/units.h"

namespace lvicalib {

StatusOr<FilterStart> InitialFilterState(const CalibrationData& d, CalibrationMode mode, const FilterRunOptions& o) {
  const std::vector<ImuSample>& imu = *d.imu;
  FilterStart out;
  ImuState& x0 = out.x0;
  x0.b_g = d.still.b_g;
  Vec3& g_W = out.g_W;
  int64_t t0;
  ExtrinsicEkf::MatX& P0 = out.P0;
  P0 = ExtrinsicEkf::MatX::Zero();
  Vec3 s_theta, s_p, s_v;
  const double s_gravity = o.initial_gravity_deg * kRadPerDeg;
  const Vec3 g_I_still = d.still.g_I;
  if (UsesCamera(mode)) {
    // The first image whose time on the IMU clock lies inside the IMU stream.
    const int64_t dt_C = SecondsToNs(d.dt_I_C0);
    size_t i0 = 0;
    while (i0 + 1 < d.frames.size() && d.frames[i0]->stamp_ns + dt_C <= imu.front().t_ns) ++i0;
    const CameraFrame& f0 = *d.frames[i0];
    t0 = f0.stamp_ns + dt_C;
    x0.nav.T_W_I = f0.board.T_C_B.Inverse() * d.T_I_C0.Inverse();
    // Gravity in I at the first image, carried from the still start by the gyro.
    if (d.gyro == nullptr || !d.gyro->Covers(t0) || !d.gyro->Covers(imu.front().t_ns)) {
      return Status::Error("the camera modes need the gyro's orientation over the recording (CalibrationData::gyro)");
    }
    const Quat q_I0_I = d.gyro->At(imu.front().t_ns).q.conjugate() * d.gyro->At(t0).q;
    g_W = x0.nav.T_W_I.q * (q_I0_I.conjugate() * g_I_still);
    const bool still = NsToSeconds(t0 - imu.front().t_ns) < d.still.duration_s;
    s_theta = Vec3::Constant(o.initial_attitude_deg * kRadPerDeg);
    s_p = Vec3::Constant(o.initial_position_m);
    s_v = Vec3::Constant(still ? o.initial_velocity_still_mps : o.initial_velocity_moving_mps);
  } else {
    t0 = imu.front().t_ns;
    x0.nav.T_W_I = Pose(d.still.q_W_I, Vec3::Zero());
    g_W = d.still.q_W_I * g_I_still;
    s_theta = Vec3::Constant(o.gauge_sigma);  // the gauge: W is this pose
    s_p = Vec3::Constant(o.gauge_sigma);
    s_v = Vec3::Constant(o.initial_velocity_still_mps);
  }
  if (t0 < imu.front().t_ns || t0 >= imu.back().t_ns) {
    return Status::Error("the first board image is outside the IMU stream");
  }
  size_t k = 0;
  while (k + 1 < imu.size() && imu[k + 1].t_ns <= t0) ++k;
  out.imu_index = k;
  out.sample = imu[k].t_ns == t0 ? imu[k] : InterpolateImu(imu[k], imu[k + 1], t0);
  P0.diagonal().head<29>() << s_theta.cwiseAbs2(), s_p.cwiseAbs2(), s_v.cwiseAbs2(),
      Vec3::Constant(o.initial_gyro_bias_radps * o.initial_gyro_bias_radps),
      Vec3::Constant(o.initial_accel_bias_mps2 * o.initial_accel_bias_mps2),
      Eigen::Vector2d::Constant(s_gravity * s_gravity), d.sigma_I_C0.cwiseAbs2(), d.sigma_I_L0.cwiseAbs2();
  if (UsesCamera(mode)) P0(ExtrinsicEkf::kDtC, ExtrinsicEkf::kDtC) = d.sigma_dt_I_C0 * d.sigma_dt_I_C0;
  if (UsesLidar(mode)) P0(ExtrinsicEkf::kDtL, ExtrinsicEkf::kDtL) = d.sigma_dt_I_L0 * d.sigma_dt_I_L0;
  return out;
}

}  // namespace lvicalib
