#include "lvicalib/config/camchain.h"

#include "yaml_fields.h"

namespace lvicalib {

namespace {

Status LoadCamera(const internal::YamlField& cam, CameraConfig* out) {
  std::string model;
  LVICALIB_RETURN_IF_ERROR(cam.GetKey("camera_model", &model));
  if (model != "pinhole") {
    return cam.Child("camera_model")
        ->Error("camera model '" + model +
                "' is not supported (pinhole with radtan, equidistant or none)");
  }
  PinholeIntrinsics& K = out->intrinsics;
  std::vector<double> v;
  LVICALIB_RETURN_IF_ERROR(cam.GetKey("intrinsics", &v, 4, "[fu, fv, pu, pv]"));
  K.fu = v[0];
  K.fv = v[1];
  K.cu = v[2];
  K.cv = v[3];
  if (K.fu <= 0 || K.fv <= 0) {
    return cam.Child("intrinsics")->Error("focal lengths should be positive, but are " +
                                          std::to_string(K.fu) + ", " + std::to_string(K.fv));
  }
  LVICALIB_RETURN_IF_ERROR(cam.GetKey("resolution", &v, 2, "[width, height]"));
  // 1e6 pixels a side is far above any camera (and keeps the casts defined).
  if (!(v[0] >= 1 && v[0] <= 1e6 && v[1] >= 1 && v[1] <= 1e6)) {
    return cam.Child("resolution")->Error("should be two whole numbers of pixels between 1 and 1000000");
  }
  K.width = static_cast<int>(v[0]);
  K.height = static_cast<int>(v[1]);
  if (K.width <= 0 || K.height <= 0 || K.width != v[0] || K.height != v[1]) {
    return cam.Child("resolution")->Error("should be two positive whole numbers of pixels");
  }
  if (K.cu < 0 || K.cu > K.width || K.cv < 0 || K.cv > K.height) {
    return cam.Child("intrinsics")->Error("principal point (" + std::to_string(K.cu) + ", " +
                                          std::to_string(K.cv) + ") is outside the " +
                                          std::to_string(K.width) + "x" +
                                          std::to_string(K.height) + " image");
  }
  std::string dist = "none";
  if (cam.Has("distortion_model")) {
    LVICALIB_RETURN_IF_ERROR(cam.GetKey("distortion_model", &dist));
  } else if (cam.Has("distortion_coeffs")) {
    // Coefficients without their model cannot be applied: which model they
    // belong to (radtan or equidistant) changes every projected corner.
    return cam.Child("distortion_coeffs")
        ->Error("distortion coefficients are given without 'distortion_model' "
                "(radtan or equidistant); add the model they belong to");
  }
  if (dist == "radtan") {
    K.distortion = DistortionModel::kRadTan;
    LVICALIB_RETURN_IF_ERROR(cam.GetKey("distortion_coeffs", &v, 4, "[k1, k2, r1, r2]"));
  } else if (dist == "equidistant") {
    K.distortion = DistortionModel::kEquidistant;
    LVICALIB_RETURN_IF_ERROR(cam.GetKey("distortion_coeffs", &v, 4, "[k1, k2, k3, k4]"));
  } else if (dist == "none") {
    K.distortion = DistortionModel::kNone;
    if (cam.Has("distortion_coeffs")) {
      LVICALIB_RETURN_IF_ERROR(cam.GetKey("distortion_coeffs", &v, -1, "[...]"));
      for (double c : v) {
        if (c != 0.0) {
          return cam.Child("distortion_coeffs")
              ->Error("non-zero distortion coefficients with distortion_model 'none' would "
                      "be ignored; name their model (radtan or equidistant)");
        }
      }
    }
    v.assign(4, 0.0);
  } else {
    return cam.Child("distortion_model")
        ->Error("distortion model '" + dist + "' is not supported (radtan, equidistant, none)");
  }
  std::copy(v.begin(), v.end(), K.coeffs.begin());
  LVICALIB_RETURN_IF_ERROR(cam.GetKey("rostopic", &out->rostopic));
  if (out->rostopic.empty() || out->rostopic[0] != '/') {
    return cam.Child("rostopic")->Error("should be a topic name starting with '/', but is '" +
                                        out->rostopic + "'");
  }
  if (cam.Has("T_cam_imu")) {
    Pose T;
    LVICALIB_RETURN_IF_ERROR(cam.Child("T_cam_imu")->Get(&T));
    out->T_C_I = T;
  }
  if (cam.Has("timeshift_cam_imu")) {
    LVICALIB_RETURN_IF_ERROR(cam.GetKey("timeshift_cam_imu", &out->timeshift_cam_imu_s));
    out->has_timeshift = true;
  }
  return Status::Ok();
}

}  // namespace

StatusOr<CameraChain> LoadCameraChain(const std::string& path) {
  auto root = internal::YamlField::LoadFile(path);
  if (!root.ok()) return root.status();
  CameraChain chain;
  chain.path = path;
  for (int i = 0;; ++i) {
    const std::string name = "cam" + std::to_string(i);
    if (!root->Has(name)) {
      break;
    }
    CameraConfig cam;
    cam.name = name;
    LVICALIB_RETURN_IF_ERROR(LoadCamera(*root->Child(name), &cam));
    chain.cameras.push_back(cam);
  }
  if (chain.cameras.empty()) {
    return Status::Error(path + ": missing key 'cam0' (a Kalibr camchain lists cam0, cam1, ...)");
  }
  return chain;
}

}  // namespace lvicalib
