#include "lvicalib/ekf/extrinsic_ekf.h"

#include <cmath>

#include <Eigen/Dense>

#include "lvicalib/logging.h"
#include "lvicalib/residuals/camera_imu_reprojection.h"
#include "lvicalib/residuals/lidar_imu_pose.h"

namespace lvicalib {

double ChiSquareQuantile(int dof, double p) {
  // Normal quantile by Acklam-like rational approximation (|error| < 1e-3 is
  // enough for a gate), then Wilson-Hilferty.
  const double t = std::sqrt(-2.0 * std::log(1.0 - p));
  const double z = t - (2.515517 + 0.802853 * t + 0.010328 * t * t) /
                           (1.0 + 1.432788 * t + 0.189269 * t * t + 0.001308 * t * t * t);
  const double k = static_cast<double>(dof);
  const double a = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - a + z * std::sqrt(a), 3);
}

ExtrinsicEkf::ExtrinsicEkf(const ImuState& imu, const Vec3& g_W, const Pose& T_I_C, const Pose& T_I_L,
                           double dt_I_C_s, double dt_I_L_s, const MatX& P0, const ImuNoise& noise,
                           const Options& options)
    : imu_(imu), u_(g_W.normalized()), g_norm_(g_W.norm()), T_I_C_(T_I_C), T_I_L_(T_I_L), dt_I_C_(dt_I_C_s),
      dt_I_L_(dt_I_L_s), P_(P0), noise_(noise), options_(options) {
  P_.block<12, kDim>(kClone, 0).setZero();
  P_.block<kDim, 12>(0, kClone).setZero();
  P_.block<6, kDim>(kOdo, 0).setZero();
  P_.block<kDim, 6>(0, kOdo).setZero();
}

void ExtrinsicEkf::DropScanClone() {
  scan_held_ = false;
  P_.block<6, kDim>(kScan, 0).setZero();
  P_.block<kDim, 6>(0, kScan).setZero();
}

void ExtrinsicEkf::HoldScanPlane(const PlaneObservation& plane_L, const PlaneCovariance& covariance) {
  DropScanClone();
  scan_held_ = true;
  T_W_Ii_ = imu_.nav.T_W_I;
  rate_Ii_ = rate();
  dt_I_L_at_Ii_ = dt_I_L_;
  ClonePoseCovariance(kScan);
  plane_L_ = plane_L;
  plane_L_covariance_ = covariance;
}

bool ExtrinsicEkf::UpdatePlanePair(const PlaneObservation& plane_C, const PlaneCovariance& covariance) {
  if (!scan_held_) return false;
  CameraLidarPlaneJacobians J;
  // The sweep's pose at its stamp plus the current LiDAR offset; the image's is now.
  Mat6 J_shift;
  Vec6 J_delta;
  const Pose T_W_Ii = ShiftPoseInTime(T_W_Ii_, rate_Ii_, dt_I_L_ - dt_I_L_at_Ii_, &J_shift, &J_delta);
  const Vec4 r = CameraLidarPlaneResidual(plane_L_, plane_C, T_W_Ii, imu_.nav.T_W_I, T_I_L_, T_I_C_, &J);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(4, kDim);
  H.block<4, 6>(0, kScan) = J.d_r_d_T_W_Ii * J_shift;
  H.block<4, 6>(0, 0) = J.d_r_d_T_W_Ij;
  H.block<4, 6>(0, kL) = J.d_r_d_T_I_L;
  H.block<4, 6>(0, kC) = J.d_r_d_T_I_C;
  H.block<4, 1>(0, kDtL) = J.d_r_d_T_W_Ii * J_delta;
  H.block<4, 1>(0, kDtC) = J.d_r_d_T_W_Ij * rate().Tangent();
  const Eigen::MatrixXd R = CameraLidarPlaneResidualCovariance(J, plane_C.n, plane_L_covariance_, covariance);
  const bool ok = Update(H, -r, R);
  DropScanClone();
  if (ok) ++plane_updates_;
  if (!ok) ++plane_gated_;
  return ok;
}

Eigen::Matrix<double, 3, 2> ExtrinsicEkf::GravityBasis() const {
  Vec3 a = std::abs(u_.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  Vec3 b1 = (a - a.dot(u_) * u_).normalized();
  Vec3 b2 = u_.cross(b1);
  Eigen::Matrix<double, 3, 2> B;
  B << b1, b2;
  return B;
}

void ExtrinsicEkf::Propagate(const ImuSample& a, const ImuSample& b) {
  Mat15 Phi15, Q15;
  const double dt = NsToSeconds(b.t_ns - a.t_ns);
  PropagateImu(a, b, g_W(), noise_, &imu_, &Phi15, &Q15);
  omega_I_ = b.omega_I - imu_.b_g;
  // The dense product was the filter's largest serial cost at 400 Hz.
  const Eigen::Matrix<double, 3, 2> gB = g_norm_ * GravityBasis();
  PropagateCovariance(Phi15, Q15, 0.5 * dt * dt * gB, dt * gB, &P_);
}

void ExtrinsicEkf::PropagateCovariance(const Mat15& Phi15, const Mat15& Q15,
                                       const Eigen::Matrix<double, 3, 2>& Phi_p_g,
                                       const Eigen::Matrix<double, 3, 2>& Phi_v_g, MatX* P_ptr) {
  MatX& P = *P_ptr;
  // Rows: M = Phi P.
  Eigen::Matrix<double, 15, kDim> M_top = Phi15 * P.topRows<15>();
  M_top.middleRows<3>(3) += Phi_p_g * P.middleRows<2>(kG);
  M_top.middleRows<3>(6) += Phi_v_g * P.middleRows<2>(kG);
  P.topRows<15>() = M_top;
  // Columns: M Phi^T.
  Eigen::Matrix<double, kDim, 15> left = P.leftCols<15>() * Phi15.transpose();
  left.middleCols<3>(3) += P.middleCols<2>(kG) * Phi_p_g.transpose();
  left.middleCols<3>(6) += P.middleCols<2>(kG) * Phi_v_g.transpose();
  P.leftCols<15>() = left;
  P.topLeftCorner<15, 15>() += Q15;
  // eval: without it `P = 0.5 * (P + P.transpose())` reads entries it has
  // already overwritten (Eigen does not guard transposed aliasing in
  // release builds) and leaves P slightly asymmetric.
  P = (0.5 * (P + P.transpose())).eval();
}

bool ExtrinsicEkf::UpdateCorners(const CameraModel& camera, const std::vector<Vec3>& X_W,
                                 const std::vector<Eigen::Vector2d>& z) {
  const int n = static_cast<int>(X_W.size());
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(2 * n, kDim);
  Eigen::VectorXd y(2 * n);
  int rows = 0;
  const Vec6 xi = rate().Tangent();
  for (int i = 0; i < n; ++i) {
    Eigen::Vector2d r;
    ReprojectionJacobians J;
    if (!CameraImuReprojectionResidual(camera, X_W[i], z[i], imu_.nav.T_W_I, T_I_C_, &r, &J)) continue;
    H.block<2, 6>(rows, 0) = J.d_r_d_T_W_I;
    H.block<2, 6>(rows, kC) = J.d_r_d_T_I_C;
    H.block<2, 1>(rows, kDtC) = J.d_r_d_T_W_I * xi;
    y.segment<2>(rows) = -r;
    rows += 2;
  }
  if (rows < 8) return false;
  H.conservativeResize(rows, Eigen::NoChange);
  y.conservativeResize(rows);
  const double s2 = options_.pixel_sigma * options_.pixel_sigma;
  if (!Update(H, y, s2 * Eigen::MatrixXd::Identity(rows, rows))) {
    ++corner_gated_;
    return false;
  }
  ++updates_;
  return true;
}

bool ExtrinsicEkf::Update(const Eigen::MatrixXd& H, const Eigen::VectorXd& y, const Eigen::MatrixXd& R) {
  const int rows = static_cast<int>(y.size());
  Eigen::MatrixXd S = H * P_ * H.transpose() + R;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
  // S = H P H^T + R is positive definite unless P or R lost it (or a NaN
  // came in): such an update is refused and counted, never applied.
  const double chi2 = ldlt.info() == Eigen::Success && ldlt.isPositive() ? y.dot(ldlt.solve(y)) : NAN;
  last_chi2_ = chi2;
  if (!std::isfinite(chi2) || chi2 < 0 || !S.allFinite()) {
    ++singular_;
    LOG_FIRST_N(WARNING, 3) << "EKF update of " << rows << " rows refused: its innovation covariance "
                            << (S.allFinite() ? "is not positive definite" : "has a non-finite entry")
                            << (y.allFinite() ? "" : " (and the innovation is not finite)");
    return false;
  }
  if (chi2 > ChiSquareQuantile(rows, options_.gate_probability)) {
    VLOG(1) << "update of " << rows << " rows gated: chi2 " << chi2 << " above "
            << ChiSquareQuantile(rows, options_.gate_probability);
    ++rejected_;
    return false;
  }
  // K = P H^T S^-1 = (S^-1 H P)^T (P and S symmetric): one solve with 49
  // right-hand sides instead of S's inverse (a board's 100-200 rows).
  const Eigen::MatrixXd K = ldlt.solve(H * P_).transpose();
  const Eigen::Matrix<double, kDim, 1> dx = K * y;
  const MatX IKH = MatX::Identity() - K * H;
  P_ = IKH * P_ * IKH.transpose() + K * R * K.transpose();
  P_ = (0.5 * (P_ + P_.transpose())).eval();  // eval: the transpose aliases P_
  // Inject the error state.
  imu_.nav.T_W_I = Plus(imu_.nav.T_W_I, dx.segment<6>(0));
  imu_.nav.v_W += dx.segment<3>(6);
  imu_.b_g += dx.segment<3>(9);
  imu_.b_a += dx.segment<3>(12);
  u_ = (u_ + GravityBasis() * dx.segment<2>(kG)).normalized();
  T_I_C_ = Plus(T_I_C_, dx.segment<6>(kC));
  T_I_L_ = Plus(T_I_L_, dx.segment<6>(kL));
  dt_I_C_ += dx(kDtC);
  dt_I_L_ += dx(kDtL);
  e_odo_ += dx.segment<6>(kOdo);
  if (cloned_) T_W_I1_ = Plus(T_W_I1_, dx.segment<6>(kClone));
  if (scan_held_) T_W_Ii_ = Plus(T_W_Ii_, dx.segment<6>(kScan));
  return true;
}

namespace {

// The odometry's drift e_odo = [e_R; e_t] acts in L1, on the left of the
// scan poses (the map moved): z = (Exp(e_R) R_true, Exp(e_R) (t_true + e_t)),
// so the drift-free pose is (Exp(-e_R) R_z, Exp(-e_R) t_z - e_t). In z's
// tangent (right rotation perturbation, additive translation) the
// corrected pose moves with e_odo by [-R_z^T 0; [t_z]x -I] to first order.
Pose RemoveDrift(const Pose& z, const Vec6& e, Mat6* d_corrected_d_e) {
  const Quat q = ExpQuat<double>(Vec3(-e.head<3>()));
  if (d_corrected_d_e) {
    d_corrected_d_e->setZero();
    d_corrected_d_e->topLeftCorner<3, 3>() = -z.R().transpose();
    d_corrected_d_e->bottomLeftCorner<3, 3>() = Skew<double>(z.t);
    d_corrected_d_e->bottomRightCorner<3, 3>() = -Mat3::Identity();
  }
  return Pose(q * z.q, q * z.t - e.tail<3>());
}

// A keyframe's match error in its own tangent, moved to the left (L1):
// rotation R eps_R, translation eps_t + [t]x R eps_R.
Mat6 LeftOfRight(const Pose& z) {
  Mat6 J = Mat6::Identity();
  J.topLeftCorner<3, 3>() = z.R();
  J.bottomLeftCorner<3, 3>() = Skew<double>(z.t) * z.R();
  return J;
}

}  // namespace

Pose ExtrinsicEkf::PredictScanPose() const {
  const Pose h = z_ref_ * PredictedScanPose(T_W_I1_, imu_.nav.T_W_I, T_I_L_);
  const Quat q = ExpQuat<double>(Vec3(e_odo_.head<3>()));
  return Pose(q * h.q, q * (h.t + e_odo_.tail<3>()));
}

void ExtrinsicEkf::ClonePoseCovariance(int slot) {
  // A stochastic clone of the IMU pose: its error equals the pose's error.
  P_.block<6, kDim>(slot, 0) = P_.block<6, kDim>(0, 0);
  P_.block<kDim, 6>(0, slot) = P_.block<kDim, 6>(0, 0);
  P_.block<6, 6>(slot, slot) = P_.block<6, 6>(0, 0);
}

void ExtrinsicEkf::CloneReference() {
  T_W_I1_ = imu_.nav.T_W_I;
  rate_I1_ = rate();
  dt_I_L_at_I1_ = dt_I_L_;
  ClonePoseCovariance(kClone);
}

bool ExtrinsicEkf::UpdateScanPose(const Pose& z_T_L1_Lk, const Mat6& covariance, bool keyframe) {
  if (!cloned_) {
    // The first scan defines L1.
    cloned_ = true;
    CloneReference();
    return true;
  }
  if (options_.model_odometry_drift) {
    Mat6 D;
    const Pose z = RemoveDrift(z_T_L1_Lk, e_odo_, &D);
    const bool used = UpdateScanPoseAgainstClone(z, covariance, &D);
    // The sweep joined the map at its estimated pose: the map's error, and so
    // every later sweep's, takes a step of about this match's own error.
    if (keyframe) {
      const Mat6 J = LeftOfRight(z_T_L1_Lk);
      P_.block<6, 6>(kOdo, kOdo) += J * (0.5 * (covariance + covariance.transpose())) * J.transpose();
    }
    return used;
  }
  if (options_.scan_reference == ScanReference::kFirstScan) {
    return UpdateScanPoseAgainstClone(z_T_L1_Lk, covariance, nullptr);
  }
  const bool moving = options_.scan_reference == ScanReference::kLastKeyframe || gated_from_first_;
  if (!moving) {
    const bool used = UpdateScanPoseAgainstClone(z_T_L1_Lk, covariance, nullptr);
    gated_from_first_ = !used;
    return used;
  }
  const RelativeScanPose rel = RelativeScanPoseBetween(z_ref_, C_ref_, z_T_L1_Lk, covariance);
  const bool used = UpdateScanPoseAgainstClone(rel.z_T_La_Lk, rel.covariance, nullptr);
  if (keyframe) {
    CloneReference();
    z_ref_ = z_T_L1_Lk;
    C_ref_ = covariance;
  }
  return used;
}

bool ExtrinsicEkf::UpdateScanPoseAgainstClone(const Pose& z, const Mat6& covariance, const Mat6* d_z_d_e_odo) {
  LidarImuPoseJacobians J;
  // The first sweep's pose at its stamp plus the current offset; this sweep's is now.
  Mat6 J_shift;
  Vec6 J_delta;
  const Pose T_W_I1 = ShiftPoseInTime(T_W_I1_, rate_I1_, dt_I_L_ - dt_I_L_at_I1_, &J_shift, &J_delta);
  const Vec6 r = LidarImuPoseResidual(z, T_W_I1, imu_.nav.T_W_I, T_I_L_, &J);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(6, kDim);
  H.block<6, 6>(0, kClone) = J.d_r_d_T_W_I1 * J_shift;
  H.block<6, 6>(0, 0) = J.d_r_d_T_W_Ik;
  H.block<6, 6>(0, kL) = J.d_r_d_T_I_L;
  H.block<6, 1>(0, kDtL) = J.d_r_d_T_W_I1 * J_delta + J.d_r_d_T_W_Ik * rate().Tangent();
  // The measurement's own noise: Sigma_z is the residual's covariance
  // (residuals/lidar_imu_pose.h, noise model), d r / d z = -I.
  const Mat6 Jz = -Mat6::Identity();
  if (d_z_d_e_odo) H.block<6, 6>(0, kOdo) = Jz * *d_z_d_e_odo;
  if (!Update(H, -r, Jz * covariance * Jz.transpose())) {
    ++scan_gated_;
    return false;
  }
  ++scan_updates_;
  return true;
}

}  // namespace lvicalib
