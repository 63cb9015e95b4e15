// Pinhole camera with radtan (plumb bob, k3 = 0) or equidistant
// (Kannala-Brandt) distortion, as Kalibr's camchain.yaml describes it.
//
// Pixel convention (OpenCV, Kalibr): u to the right, v down, the centre of
// pixel (i, j) at (u, v) = (i, j), so pixel i covers [i - 0.5, i + 0.5].
// Camera frame C: z along the optical axis, x right, y down.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

namespace lvicalib {

enum class DistortionModel {
  kNone,
  kRadTan,       ///< k1, k2, p1, p2 (+ optional k3, PinholeIntrinsics::radtan_k3)
  kEquidistant,  ///< k1, k2, k3, k4
};
std::string DistortionModelName(DistortionModel model);

/// Pinhole intrinsics in pixels.
struct PinholeIntrinsics {
  double fu = 0, fv = 0;  ///< focal lengths, px
  double cu = 0, cv = 0;  ///< principal point, px
  DistortionModel distortion = DistortionModel::kNone;
  std::array<double, 4> coeffs = {0, 0, 0, 0};
  /// Sixth-order radial term of OpenCV's plumb bob (radtan only). Kalibr's
  /// radtan has none (0); OpenCV calibrations may carry it.
  double radtan_k3 = 0.0;
  int width = 0, height = 0;  ///< px
};

class CameraModel {
 public:
  explicit CameraModel(const PinholeIntrinsics& k) : k_(k) {}
  const PinholeIntrinsics& intrinsics() const { return k_; }

  /// Distortion of normalised coordinates m = (x/z, y/z); J_d_m its 2x2
  /// Jacobian if not null.
  Eigen::Vector2d Distort(const Eigen::Vector2d& m, Eigen::Matrix2d* J_d_m = nullptr) const;
  /// Inverse of Distort by Newton's method (converges to 1e-12 within the
  /// image for the distortion of real lenses); false if it did not converge.
  bool Undistort(const Eigen::Vector2d& d, Eigen::Vector2d* m) const;

  /// Projects p_C (z > 0) to pixels; J_uv_p the 2x3 Jacobian if not null.
  /// Returns false when z <= 0.
  bool Project(const Eigen::Vector3d& p_C,
               Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J_uv_p = nullptr) const;
  /// The ray (x, y, 1) through pixel uv; false if undistortion failed.
  bool Unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* ray_C) const;

 private:
  PinholeIntrinsics k_;
};

}  // namespace lvicalib
