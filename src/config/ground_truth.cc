#include "lvicalib/config/ground_truth.h"

#include "yaml_fields.h"

namespace lvicalib {

StatusOr<GroundTruth> LoadGroundTruth(const std::string& path) {
  auto root = internal::YamlField::LoadFile(path);
  if (!root.ok()) return root.status();
  GroundTruth gt;
  gt.path = path;
  LVICALIB_RETURN_IF_ERROR(root->Child("T_I_L").ok() ? root->Child("T_I_L")->Get(&gt.T_I_L)
                                                     : root->Child("T_I_L").status());
  LVICALIB_RETURN_IF_ERROR(root->Child("T_I_C").ok() ? root->Child("T_I_C")->Get(&gt.T_I_C)
                                                     : root->Child("T_I_C").status());
  gt.T_C_L = gt.T_I_C.Inverse() * gt.T_I_L;
  auto board = root->Child("board");
  if (!board.ok()) return board.status();
  auto twb = board->Child("T_W_B");
  if (!twb.ok()) return twb.status();
  LVICALIB_RETURN_IF_ERROR(twb->Get(&gt.T_W_B));
  LVICALIB_RETURN_IF_ERROR(root->GetKey("dt_I_C_s", &gt.dt_I_C_s));
  LVICALIB_RETURN_IF_ERROR(root->GetKey("dt_I_L_s", &gt.dt_I_L_s));
  std::vector<double> v;
  LVICALIB_RETURN_IF_ERROR(root->GetKey("gravity_W", &v, 3, "[x, y, z] in m/s^2"));
  gt.gravity_W = Vec3(v[0], v[1], v[2]);
  auto imu = root->Child("imu");
  if (!imu.ok()) return imu.status();
  LVICALIB_RETURN_IF_ERROR(imu->GetKey("initial_gyro_bias", &v, 3, "[x, y, z] in rad/s"));
  gt.initial_gyro_bias = Vec3(v[0], v[1], v[2]);
  LVICALIB_RETURN_IF_ERROR(imu->GetKey("initial_accel_bias", &v, 3, "[x, y, z] in m/s^2"));
  gt.initial_accel_bias = Vec3(v[0], v[1], v[2]);
  return gt;
}

}  // namespace lvicalib
