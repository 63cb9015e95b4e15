#include "lvicalib/frontend/board_order.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "lvicalib/time.h"

namespace lvicalib {

std::string BoardOrderSummary::Describe() const {
  char buf[200];
  std::snprintf(buf, sizeof(buf),
                "board order (cols + rows even): %d frames, %d turned by 180 degrees to the first frame's order, "
                "%d refused as too close to call",
                frames, flipped, refused);
  return buf;
}

namespace {

/// Rotation sigma of a board pose, rad: the root of the trace of its
/// rotation block.
double RotationSigma(const BoardPose& b) {
  const double tr = b.covariance.block<3, 3>(0, 0).trace();
  return std::isfinite(tr) && tr > 0 ? std::sqrt(tr) : 0.0;
}

/// T_C_B F and its covariance: with R' = R Rz, t' = R c + t, the
/// perturbation (R Exp(dtheta), t + dt) maps to dtheta' = Rz^T dtheta,
/// dt' = dt - R [c]x dtheta.
void TurnBoard(const BoardTarget& t, CameraFrame* f) {
  const Vec3 c((t.cols - 1) * t.col_spacing_m, (t.rows - 1) * t.row_spacing_m, 0.0);
  const Mat3 Rz = ExpSO3(Vec3(0, 0, M_PI));
  const Pose& T = f->board.T_C_B;
  const Mat3 R = T.R();
  Mat6 J = Mat6::Zero();
  J.block<3, 3>(0, 0) = Rz.transpose();
  J.block<3, 3>(3, 0) = -R * Skew(c);
  J.block<3, 3>(3, 3) = Mat3::Identity();
  f->board.covariance = J * f->board.covariance * J.transpose();
  f->board.T_C_B = T * Pose(Rz, c);
  std::reverse(f->corners_px.begin(), f->corners_px.end());
  BoardPlaneInCamera(f->board.T_C_B, &f->n_C, &f->d_C);
}

}  // namespace

BoardOrderSummary ResolveBoardOrder(const BoardTarget& target, const ImuAngleFn& imu_angle,
                                    const BoardOrderOptions& o, std::vector<CameraFrame>* frames) {
  BoardOrderSummary s;
  const CameraFrame* ref = nullptr;
  const Pose turn(ExpSO3(Vec3(0, 0, M_PI)), Vec3::Zero());
  for (CameraFrame& f : *frames) {
    if (f.verdict != FrameVerdict::kAccepted) continue;
    if (f.order_resolved) {
      ref = &f;
      continue;
    }
    ++s.frames;
    if (ref == nullptr) {  // the first: its order defines B
      f.order_resolved = true;
      ref = &f;
      continue;
    }
    std::optional<ImuAngle> imu;
    if (imu_angle) imu = imu_angle(ref->stamp_ns, f.stamp_ns);
    const double expected = imu ? imu->angle_rad : 0.0;
    const Quat q_ref = ref->board.T_C_B.q;
    const double as_is = std::abs(AngleBetween(q_ref, f.board.T_C_B.q) - expected);
    const double turned = std::abs(AngleBetween(q_ref, (f.board.T_C_B * turn).q) - expected);
    const double sigma_poses = std::hypot(RotationSigma(ref->board), RotationSigma(f.board));
    bool callable;
    if (imu) {
      callable = std::abs(as_is - turned) > o.margin_sigmas * std::hypot(imu->sigma_rad, sigma_poses);
    } else {
      // The true turn is at most max_rate dt, the wrong order's at least pi
      // minus that: the smaller angle is the right one while max_rate dt
      // stays below pi / 2 with the poses' margin.
      callable = o.max_rate_radps * NsToSeconds(f.stamp_ns - ref->stamp_ns) + o.margin_sigmas * sigma_poses < M_PI / 2;
    }
    if (!callable) {
      f.verdict = FrameVerdict::kOrderUnknown;
      ++s.refused;
      continue;
    }
    if (turned < as_is) {
      TurnBoard(target, &f);
      ++s.flipped;
    }
    f.order_resolved = true;
    ref = &f;
  }
  return s;
}

}  // namespace lvicalib
