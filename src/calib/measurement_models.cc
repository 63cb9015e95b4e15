#include "lvicalib/calib/measurement_models.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "lvicalib/units.h"

namespace lvicalib {

PlaneCovariance CameraPlaneNoise(const CameraFrame& f, const BoardExtent* e, const MeasurementModelOptions& o) {
  const Vec3 centre_B =
      e ? Vec3(0.5 * (e->x_min + e->x_max), 0.5 * (e->y_min + e->y_max), 0.0) : Vec3::Zero();
  if (o.plane_noise_model == MeasurementModelOptions::PlaneNoiseModel::kCoupled) {
    return BoardPlaneCovarianceInCamera(f.board.T_C_B, f.board.covariance) +
           IsotropicPlaneCovariance(f.n_C, f.board.T_C_B * centre_B, o.camera_plane_angle_deg * kRadPerDeg,
                                    o.camera_plane_distance_m);
  }
  const Mat6& C = f.board.covariance;
  const Mat3 R = f.board.T_C_B.R();
  const double var_a = std::max({(R.col(0).transpose() * C.block<3, 3>(0, 0) * R.col(0))(0),
                                 (R.col(1).transpose() * C.block<3, 3>(0, 0) * R.col(1))(0), 0.0});
  const double var_d = std::max(0.0, (f.n_C.transpose() * C.block<3, 3>(3, 3) * f.n_C)(0));
  // About the foot of the perpendicular: no tilt-distance correlation.
  return IsotropicPlaneCovariance(f.n_C, -f.d_C * f.n_C, std::max(o.camera_plane_angle_deg * kRadPerDeg, std::sqrt(var_a)),
                                  std::max(o.camera_plane_distance_m, std::sqrt(var_d)));
}

bool FindSweepBoardPlane(const CalibrationData& d, const MeasurementModelOptions& o, const LidarScan& scan,
                         const Pose& T_W_Ik, const Pose& T_I_L, int64_t dt_I_C_ns, PlanePairObservation* out) {
  if (!d.board_extent ||
      NearestFrame(d.frames, scan.stamp_ns - dt_I_C_ns, SecondsToNs(o.plane_image_window_s)) == nullptr) {
    return false;
  }
  const Pose T_Lk_B = T_I_L.Inverse() * T_W_Ik.Inverse();
  BoardPlaneOptions bo = o.board_plane;
  bo.point_noise_m = d.lidar_point_noise_m;
  auto plane = ExtractBoardPlane(ScanPointsL(scan), PredictBoard(T_Lk_B, Pose(), *d.board_extent), bo);
  if (!plane.ok()) return false;
  out->plane_L = {plane->n_L, plane->d_L};
  out->covariance_L = LidarPlaneNoise(*plane, o);
  return true;
}

PlaneCovariance LidarPlaneNoise(const LidarBoardPlane& plane, const MeasurementModelOptions& o) {
  if (o.plane_noise_model == MeasurementModelOptions::PlaneNoiseModel::kCoupled) {
    return plane.covariance + IsotropicPlaneCovariance(plane.n_L, plane.centroid_L, o.lidar_plane_angle_deg * kRadPerDeg,
                                                       o.lidar_plane_distance_m);
  }
  // Independent: each part with its marginal from the fit, floored. The
  // tilt keeps the fit's two principal directions (the board's short side
  // is the less constrained); d, the distance at the LiDAR, keeps the
  // c^T S c that its tilt about the inliers' centroid c adds.
  const Mat3 tangent = Mat3::Identity() - plane.n_L * plane.n_L.transpose();
  const Mat3 S = tangent * plane.covariance.topLeftCorner<3, 3>() * tangent;
  const Eigen::SelfAdjointEigenSolver<Mat3> es(0.5 * (S + S.transpose()));
  const double floor2 = std::pow(o.lidar_plane_angle_deg * kRadPerDeg, 2);
  PlaneCovariance P = PlaneCovariance::Zero();
  for (int k = 0; k < 3; ++k) {
    const Vec3 v = es.eigenvectors().col(k);
    if (std::abs(v.dot(plane.n_L)) > 0.5) continue;  // the normal's own direction: no variance
    P.topLeftCorner<3, 3>() += std::max(floor2, es.eigenvalues()(k)) * v * v.transpose();
  }
  P(3, 3) = std::max(plane.covariance(3, 3), o.lidar_plane_distance_m * o.lidar_plane_distance_m);
  return P;
}

Mat6 ScanCovariance(const Mat6& information, const MeasurementModelOptions& o) {
  Mat6 info = information;
  info.diagonal().array() += 1e-6;
  const Mat6 cov = InflatedScanCovariance(info.inverse(), o.scan_covariance_scale, o.scan_rotation_floor_deg,
                                          o.scan_translation_floor_m);
  return 0.5 * (cov + cov.transpose());
}

Mat6 InflatedScanCovariance(const Mat6& covariance, double scale, double rotation_floor_deg,
                            double translation_floor_m) {
  Mat6 cov = scale * covariance;
  cov.diagonal().head<3>().array() += std::pow(rotation_floor_deg * kRadPerDeg, 2);
  cov.diagonal().tail<3>().array() += std::pow(translation_floor_m, 2);
  return cov;
}

}  // namespace lvicalib
