// The camera-LiDAR plane residual on real data: 40 board observations of
// acfr/cam_lidar_calibration (VLP-16 + camera), minimised over T_C_L alone
// by Gauss-Newton, against the authors' published extrinsic.
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "lvicalib/residuals/camera_lidar_plane.h"

namespace lvicalib {
namespace {

const std::string kDir = std::string(LVICALIB_TEST_DATA_DIR) + "/real/acfr_vlp16_chessboard_features/";

std::vector<Vec3> ReadTriples(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path << " is missing";
  std::vector<Vec3> out;
  for (std::string line; std::getline(in, line);) {
    std::stringstream ss(line);
    Vec3 v;
    char c;
    if (ss >> v.x() >> c >> v.y() >> c >> v.z()) out.push_back(v);
  }
  return out;
}

PlaneObservation Plane(const Vec3& centre_m, const Vec3& normal) {
  PlaneObservation p{normal.normalized(), -normal.normalized().dot(centre_m)};
  if (p.d < 0) {
    p.n = -p.n;
    p.d = -p.d;
  }
  return p;
}

TEST(CameraLidarPlaneReal, AcfrBoardsReproduceThePublishedExtrinsic) {
  const auto rows = ReadTriples(kDir + "poses.csv");
  ASSERT_EQ(rows.size(), 40u * 19u);
  std::vector<PlaneObservation> cam, lidar;
  for (int s = 0; s < 40; ++s) {
    const Vec3* r = &rows[s * 19];
    cam.push_back(Plane(r[0] * 1e-3, r[1]));
    lidar.push_back(Plane(r[6] * 1e-3, r[7]));
  }
  // Reference: the mean of the authors' optimised extrinsics (T_lidar_camera,
  // R = Rz(yaw) Ry(pitch) Rx(roll)) in calibration_quickstart.csv.
  std::ifstream in(kDir + "calibration_quickstart.csv");
  std::string line;
  std::getline(in, line);
  Vec6 mean = Vec6::Zero();
  int n = 0;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    Vec6 v;
    char c;
    ss >> v(0) >> c >> v(1) >> c >> v(2) >> c >> v(3) >> c >> v(4) >> c >> v(5);
    if (ss) {
      mean += v;
      ++n;
    }
  }
  ASSERT_GT(n, 0);
  mean /= n;
  const Pose T_L_C_ref(RotationFromRpy(mean(0), mean(1), mean(2)), mean.tail<3>());
  const Pose T_C_L_ref = T_L_C_ref.Inverse();

  // No initial guess: rotation from the normals (Kabsch), translation from
  // the distances (linear least squares), then Gauss-Newton on the residual
  // with T_W_Ii = T_W_Ij = T_I_C = identity, so T_I_L is T_C_L.
  Mat3 H = Mat3::Zero();
  for (int s = 0; s < 40; ++s) H += cam[s].n * lidar[s].n.transpose();
  const Mat3 R = NearestRotation(H);  // n_C = R n_L
  Eigen::MatrixXd A(40, 3);
  Eigen::VectorXd b(40);
  for (int s = 0; s < 40; ++s) {
    A.row(s) = cam[s].n.transpose();
    b(s) = lidar[s].d - cam[s].d;
  }
  Pose T_C_L(R, A.colPivHouseholderQr().solve(b));
  // Weights: 1 degree of normal, 1 cm of distance.
  const double w_R = 1.0 / (M_PI / 180.0), w_p = 1.0 / 0.01;
  for (int it = 0; it < 20; ++it) {
    Mat6 JtJ = Mat6::Zero();
    Vec6 Jtr = Vec6::Zero();
    for (int s = 0; s < 40; ++s) {
      CameraLidarPlaneJacobians J;
      Vec4 r = CameraLidarPlaneResidual(lidar[s], cam[s], Pose(), Pose(), T_C_L, Pose(), &J);
      Eigen::Matrix<double, 4, 6> Jx = J.d_r_d_T_I_L;
      Jx.topRows<3>() *= w_R;
      Jx.row(3) *= w_p;
      r.head<3>() *= w_R;
      r(3) *= w_p;
      JtJ += Jx.transpose() * Jx;
      Jtr += Jx.transpose() * r;
    }
    const Vec6 delta = -JtJ.ldlt().solve(Jtr);
    T_C_L = Plus(T_C_L, delta);
    if (delta.norm() < 1e-10) break;
  }
  const double rot_deg = AngleBetween(T_C_L.q, T_C_L_ref.q) * 180 / M_PI;
  const double trans_m = (T_C_L.t - T_C_L_ref.t).norm();
  // The authors' own runs (different sample subsets, a cost with board
  // centres and corners too) spread over 123 mm in z; planes alone leave the
  // translation along the boards' in-plane directions weakly constrained.
  // Measured: 0.38 degree and 23.4 mm from their mean (20.5 mm from the
  // typical value quoted in PROVENANCE.md), inside the spread of their runs.
  std::printf("ACFR 40 boards: T_C_L within %.3f deg and %.1f mm of the mean of the authors' %d runs\n",
              rot_deg, 1e3 * trans_m, n);
  EXPECT_LT(rot_deg, 1.0);
  EXPECT_LT(trans_m, 0.025);
}

}  // namespace
}  // namespace lvicalib
