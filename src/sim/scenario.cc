#include "lvicalib/sim/scenario.h"

#include <cmath>

#include "../config/yaml_fields.h"
#include "lvicalib/units.h"

namespace lvicalib::sim {
namespace {

using internal::YamlField;

/// Optional scalar or string: read when present, else keep the default.
template <typename T>
Status Opt(const YamlField& node, const char* key, T* out) {
  if (!node.Has(key)) return Status::Ok();
  return node.GetKey(key, out);
}

Status OptVec3(const YamlField& node, const char* key, Vec3* out) {
  if (!node.Has(key)) return Status::Ok();
  std::vector<double> v;
  LVICALIB_RETURN_IF_ERROR(node.GetKey(key, &v, 3, "[x, y, z]"));
  *out = Vec3(v[0], v[1], v[2]);
  return Status::Ok();
}

Status Positive(const YamlField& node, const char* key, double value) {
  if (!(value > 0.0)) {
    return node.Has(key) ? node.Child(key)->Error("should be positive")
                         : node.Error(std::string(key) + " should be positive");
  }
  return Status::Ok();
}

Status LoadMount(const YamlField& node, const char* key, bool rotation_only, Pose* out) {
  auto m = node.Child(key);
  if (!m.ok()) return m.status();
  LVICALIB_RETURN_IF_ERROR(m->CheckKnownKeys({"rpy_deg", "xyz_m"}));
  std::vector<double> rpy, xyz = {0, 0, 0};
  LVICALIB_RETURN_IF_ERROR(m->GetKey("rpy_deg", &rpy, 3, "[roll, pitch, yaw] in degrees"));
  if (m->Has("xyz_m")) {
    LVICALIB_RETURN_IF_ERROR(m->GetKey("xyz_m", &xyz, 3, "[x, y, z] in metres"));
  }
  if (rotation_only && Vec3(xyz[0], xyz[1], xyz[2]).norm() > 0) {
    return m->Child("xyz_m")->Error("the IMU is the origin of the rig frame: its xyz must be zero");
  }
  *out = Pose(RotationFromRpy(rpy[0] * kRadPerDeg, rpy[1] * kRadPerDeg, rpy[2] * kRadPerDeg),
              Vec3(xyz[0], xyz[1], xyz[2]));
  return Status::Ok();
}

Status LoadImu(const YamlField& n, ImuSimConfig* c) {
  LVICALIB_RETURN_IF_ERROR(n.CheckKnownKeys(
      {"topic", "frame_id", "rate_hz", "gyroscope_noise_density", "gyroscope_random_walk",
       "accelerometer_noise_density", "accelerometer_random_walk", "initial_gyro_bias",
       "initial_accel_bias"}));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "topic", &c->topic));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "frame_id", &c->frame_id));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "rate_hz", &c->rate_hz));
  LVICALIB_RETURN_IF_ERROR(Positive(n, "rate_hz", c->rate_hz));
  for (auto [key, v] : {std::pair<const char*, double*>{"gyroscope_noise_density",
                                                        &c->gyroscope_noise_density},
                        {"gyroscope_random_walk", &c->gyroscope_random_walk},
                        {"accelerometer_noise_density", &c->accelerometer_noise_density},
                        {"accelerometer_random_walk", &c->accelerometer_random_walk}}) {
    LVICALIB_RETURN_IF_ERROR(n.GetKey(key, v));
    if (*v < 0) return n.Child(key)->Error("should be >= 0 (0 turns the noise off)");
  }
  LVICALIB_RETURN_IF_ERROR(OptVec3(n, "initial_gyro_bias", &c->initial_gyro_bias));
  LVICALIB_RETURN_IF_ERROR(OptVec3(n, "initial_accel_bias", &c->initial_accel_bias));
  return Status::Ok();
}

Status LoadLidar(const YamlField& n, LidarSimConfig* c) {
  LVICALIB_RETURN_IF_ERROR(n.CheckKnownKeys(
      {"topic", "frame_id", "layout", "organized", "beams", "elevation_deg", "columns", "rate_hz",
       "range_noise_m", "dropout", "min_range_m", "max_range_m", "dt_I_L_s"}));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "topic", &c->topic));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "frame_id", &c->frame_id));
  if (n.Has("layout")) {
    std::string name;
    LVICALIB_RETURN_IF_ERROR(n.GetKey("layout", &name));
    auto layout = ParseLidarDriverLayout(name);
    if (!layout.ok()) return n.Child("layout")->Error(layout.status().message());
    c->layout = *layout;
  }
  LVICALIB_RETURN_IF_ERROR(Opt(n, "organized", &c->organized));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "beams", &c->beams));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "columns", &c->columns));
  if (c->beams < 1 || c->beams > 512) return n.Error("beams should be 1..512");
  if (c->columns < 8 || c->columns > 8192) return n.Error("columns should be 8..8192");
  if (n.Has("elevation_deg")) {
    std::vector<double> e;
    LVICALIB_RETURN_IF_ERROR(n.GetKey("elevation_deg", &e, 2, "[min, max] in degrees"));
    if (!(e[0] < e[1]) || e[0] < -90 || e[1] > 90) {
      return n.Child("elevation_deg")->Error("should be [min, max] with -90 <= min < max <= 90");
    }
    c->min_elevation_deg = e[0];
    c->max_elevation_deg = e[1];
  }
  LVICALIB_RETURN_IF_ERROR(Opt(n, "rate_hz", &c->rate_hz));
  LVICALIB_RETURN_IF_ERROR(Positive(n, "rate_hz", c->rate_hz));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "range_noise_m", &c->range_noise_m));
  if (c->range_noise_m < 0) return n.Child("range_noise_m")->Error("should be >= 0");
  LVICALIB_RETURN_IF_ERROR(Opt(n, "dropout", &c->dropout));
  if (c->dropout < 0 || c->dropout >= 1) return n.Child("dropout")->Error("should be in [0, 1)");
  LVICALIB_RETURN_IF_ERROR(Opt(n, "min_range_m", &c->min_range_m));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "max_range_m", &c->max_range_m));
  if (!(c->min_range_m >= 0 && c->max_range_m > c->min_range_m)) {
    return n.Error("ranges should satisfy 0 <= min_range_m < max_range_m");
  }
  LVICALIB_RETURN_IF_ERROR(Opt(n, "dt_I_L_s", &c->dt_I_L_s));
  return Status::Ok();
}

Status LoadCamera(const YamlField& n, CameraSimConfig* c) {
  LVICALIB_RETURN_IF_ERROR(n.CheckKnownKeys(
      {"topic", "frame_id", "encoding", "rate_hz", "resolution", "intrinsics", "distortion_model",
       "distortion_coeffs", "blur_sigma_px", "noise_sigma", "supersampling", "gray_levels",
       "dt_I_C_s"}));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "topic", &c->topic));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "frame_id", &c->frame_id));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "encoding", &c->encoding));
  if (c->encoding != "mono8" && c->encoding != "png") {
    return n.Child("encoding")->Error("should be mono8 (sensor_msgs/Image) or png (CompressedImage)");
  }
  LVICALIB_RETURN_IF_ERROR(Opt(n, "rate_hz", &c->rate_hz));
  LVICALIB_RETURN_IF_ERROR(Positive(n, "rate_hz", c->rate_hz));
  PinholeIntrinsics& K = c->intrinsics;
  std::vector<double> v;
  LVICALIB_RETURN_IF_ERROR(n.GetKey("resolution", &v, 2, "[width, height]"));
  K.width = static_cast<int>(v[0]);
  K.height = static_cast<int>(v[1]);
  if (K.width < 16 || K.height < 16) return n.Child("resolution")->Error("should be >= 16 px");
  LVICALIB_RETURN_IF_ERROR(n.GetKey("intrinsics", &v, 4, "[fu, fv, pu, pv]"));
  K.fu = v[0];
  K.fv = v[1];
  K.cu = v[2];
  K.cv = v[3];
  if (K.fu <= 0 || K.fv <= 0) return n.Child("intrinsics")->Error("focal lengths should be positive");
  std::string model = "none";
  LVICALIB_RETURN_IF_ERROR(Opt(n, "distortion_model", &model));
  if (model == "radtan") {
    K.distortion = DistortionModel::kRadTan;
  } else if (model == "equidistant") {
    K.distortion = DistortionModel::kEquidistant;
  } else if (model != "none") {
    return n.Child("distortion_model")->Error("should be radtan, equidistant or none");
  }
  if (K.distortion != DistortionModel::kNone) {
    LVICALIB_RETURN_IF_ERROR(n.GetKey("distortion_coeffs", &v, 4, "four coefficients"));
    std::copy(v.begin(), v.end(), K.coeffs.begin());
  }
  LVICALIB_RETURN_IF_ERROR(Opt(n, "blur_sigma_px", &c->blur_sigma_px));
  LVICALIB_RETURN_IF_ERROR(Opt(n, "noise_sigma", &c->noise_sigma));
  if (c->blur_sigma_px < 0 || c->noise_sigma < 0) return n.Error("blur and noise should be >= 0");
  LVICALIB_RETURN_IF_ERROR(Opt(n, "supersampling", &c->supersampling));
  if (c->supersampling < 1 || c->supersampling > 32) {
    return n.Child("supersampling")->Error("should be 1..32");
  }
  if (n.Has("gray_levels")) {
    LVICALIB_RETURN_IF_ERROR(n.GetKey("gray_levels", &v, 3, "[black, white, background]"));
    c->board_black = v[0];
    c->board_white = v[1];
    c->background = v[2];
  }
  LVICALIB_RETURN_IF_ERROR(Opt(n, "dt_I_C_s", &c->dt_I_C_s));
  return Status::Ok();
}

Status LoadBox(const YamlField& n, Box* b) {
  std::vector<double> lo, hi;
  LVICALIB_RETURN_IF_ERROR(n.GetKey("min", &lo, 3, "[x, y, z]"));
  LVICALIB_RETURN_IF_ERROR(n.GetKey("max", &hi, 3, "[x, y, z]"));
  b->min = Vec3(lo[0], lo[1], lo[2]);
  b->max = Vec3(hi[0], hi[1], hi[2]);
  if (!((b->max - b->min).array() > 0).all()) return n.Error("max should exceed min on every axis");
  return Status::Ok();
}

Status LoadScene(const YamlField& n, SceneConfig* s) {
  LVICALIB_RETURN_IF_ERROR(n.CheckKnownKeys({"room", "boxes", "pillars"}));
  LVICALIB_RETURN_IF_ERROR(LoadBox(*n.Child("room"), &s->room));
  if (n.Has("boxes")) {
    const YamlField list = *n.Child("boxes");
    for (size_t i = 0; i < list.node().size(); ++i) {
      Box b;
      LVICALIB_RETURN_IF_ERROR(
          LoadBox(YamlField(list.file(), list.key_path() + "[" + std::to_string(i) + "]",
                            list.node()[i]),
                  &b));
      s->boxes.push_back(b);
    }
  }
  if (n.Has("pillars")) {
    const YamlField list = *n.Child("pillars");
    for (size_t i = 0; i < list.node().size(); ++i) {
      const YamlField p(list.file(), list.key_path() + "[" + std::to_string(i) + "]", list.node()[i]);
      std::vector<double> v;
      LVICALIB_RETURN_IF_ERROR(p.Get(&v, 3, "[x, y, radius]"));
      if (!(v[2] > 0)) return p.Error("radius should be positive");
      s->pillars.push_back(Pillar{v[0], v[1], v[2]});
    }
  }
  return Status::Ok();
}

}  // namespace

StatusOr<Scenario> LoadScenario(const std::string& path) {
  auto root = YamlField::LoadFile(path);
  if (!root.ok()) return root.status();
  const YamlField& r = *root;
  LVICALIB_RETURN_IF_ERROR(r.CheckKnownKeys({"name", "seed", "duration_s", "start_time_s",
                                             "gravity_m_s2", "bag_compression", "rig", "imu",
                                             "lidar", "camera", "board", "scene", "motion"}));
  Scenario s;
  s.path = path;
  LVICALIB_RETURN_IF_ERROR(r.GetKey("name", &s.name));
  int seed = 1;
  LVICALIB_RETURN_IF_ERROR(Opt(r, "seed", &seed));
  s.seed = static_cast<uint64_t>(seed);
  LVICALIB_RETURN_IF_ERROR(Opt(r, "duration_s", &s.duration_s));
  LVICALIB_RETURN_IF_ERROR(Positive(r, "duration_s", s.duration_s));
  LVICALIB_RETURN_IF_ERROR(Opt(r, "start_time_s", &s.start_time_s));
  if (s.start_time_s < 1.0) return r.Child("start_time_s")->Error("should be >= 1 s (ROS time)");
  LVICALIB_RETURN_IF_ERROR(Opt(r, "gravity_m_s2", &s.gravity_m_s2));
  LVICALIB_RETURN_IF_ERROR(Opt(r, "bag_compression", &s.bag_compression));
  if (s.bag_compression != "none" && s.bag_compression != "lz4" && s.bag_compression != "bz2") {
    return r.Child("bag_compression")->Error("should be none, lz4 or bz2");
  }
  const auto rig = r.Child("rig");
  if (!rig.ok()) return rig.status();
  LVICALIB_RETURN_IF_ERROR(rig->CheckKnownKeys({"imu", "lidar", "camera"}));
  LVICALIB_RETURN_IF_ERROR(LoadMount(*rig, "imu", true, &s.T_R_I));
  LVICALIB_RETURN_IF_ERROR(LoadMount(*rig, "lidar", false, &s.T_R_L));
  LVICALIB_RETURN_IF_ERROR(LoadMount(*rig, "camera", false, &s.T_R_C));
  LVICALIB_RETURN_IF_ERROR(LoadImu(*r.Child("imu"), &s.imu));
  LVICALIB_RETURN_IF_ERROR(LoadLidar(*r.Child("lidar"), &s.lidar));
  LVICALIB_RETURN_IF_ERROR(LoadCamera(*r.Child("camera"), &s.camera));

  const YamlField b = *r.Child("board");
  LVICALIB_RETURN_IF_ERROR(b.CheckKnownKeys(
      {"type", "cols", "rows", "spacing_m", "tag_cols", "tag_rows", "tag_size_m", "tag_spacing", "margin_m",
       "center_m", "yaw_deg", "stand_radius_m"}));
  if (b.Has("type")) LVICALIB_RETURN_IF_ERROR(b.GetKey("type", &s.board.type));
  if (s.board.type != "checkerboard" && s.board.type != "aprilgrid") {
    return b.Child("type")->Error("should be checkerboard or aprilgrid, but is '" + s.board.type + "'");
  }
  if (s.board.IsAprilGrid()) {
    LVICALIB_RETURN_IF_ERROR(b.GetKey("tag_cols", &s.board.tag_cols));
    LVICALIB_RETURN_IF_ERROR(b.GetKey("tag_rows", &s.board.tag_rows));
    if (s.board.tag_cols < 2 || s.board.tag_rows < 2 || s.board.tag_cols * s.board.tag_rows > 587) {
      return b.Error("an AprilGrid needs 2x2 to 587 tags (tag36h11's codes)");
    }
    LVICALIB_RETURN_IF_ERROR(b.GetKey("tag_size_m", &s.board.tag_size_m));
    LVICALIB_RETURN_IF_ERROR(Positive(b, "tag_size_m", s.board.tag_size_m));
    LVICALIB_RETURN_IF_ERROR(b.GetKey("tag_spacing", &s.board.tag_spacing));
    if (!(s.board.tag_spacing > 0 && s.board.tag_spacing <= 1)) return b.Child("tag_spacing")->Error("should be in (0, 1]");
  } else {
    LVICALIB_RETURN_IF_ERROR(b.GetKey("cols", &s.board.cols));
    LVICALIB_RETURN_IF_ERROR(b.GetKey("rows", &s.board.rows));
    if (s.board.cols < 2 || s.board.rows < 2) return b.Error("a board needs >= 2x2 inner corners");
    LVICALIB_RETURN_IF_ERROR(b.GetKey("spacing_m", &s.board.spacing_m));
    LVICALIB_RETURN_IF_ERROR(Positive(b, "spacing_m", s.board.spacing_m));
  }
  LVICALIB_RETURN_IF_ERROR(Opt(b, "margin_m", &s.board.margin_m));
  LVICALIB_RETURN_IF_ERROR(OptVec3(b, "center_m", &s.board.center_W));
  LVICALIB_RETURN_IF_ERROR(Opt(b, "yaw_deg", &s.board.yaw_deg));
  LVICALIB_RETURN_IF_ERROR(Opt(b, "stand_radius_m", &s.board.stand_radius_m));

  LVICALIB_RETURN_IF_ERROR(LoadScene(*r.Child("scene"), &s.scene));

  const YamlField m = *r.Child("motion");
  LVICALIB_RETURN_IF_ERROR(m.CheckKnownKeys(
      {"center_m", "static_start_s", "ramp_s", "translation_amplitude_m",
       "translation_frequency_hz", "rotation_amplitude_deg", "rotation_frequency_hz"}));
  LVICALIB_RETURN_IF_ERROR(OptVec3(m, "center_m", &s.motion.center_W));
  LVICALIB_RETURN_IF_ERROR(Opt(m, "static_start_s", &s.motion.static_start_s));
  LVICALIB_RETURN_IF_ERROR(Opt(m, "ramp_s", &s.motion.ramp_s));
  LVICALIB_RETURN_IF_ERROR(Positive(m, "ramp_s", s.motion.ramp_s));
  LVICALIB_RETURN_IF_ERROR(OptVec3(m, "translation_amplitude_m", &s.motion.translation_amplitude_m));
  LVICALIB_RETURN_IF_ERROR(OptVec3(m, "translation_frequency_hz", &s.motion.translation_frequency_hz));
  LVICALIB_RETURN_IF_ERROR(OptVec3(m, "rotation_amplitude_deg", &s.motion.rotation_amplitude_deg));
  LVICALIB_RETURN_IF_ERROR(OptVec3(m, "rotation_frequency_hz", &s.motion.rotation_frequency_hz));
  if (s.motion.static_start_s < 0) return m.Child("static_start_s")->Error("should be >= 0");

  const Box& room = s.scene.room;
  for (const auto& [what, p] : {std::pair<const char*, Vec3>{"motion.center_m", s.motion.center_W},
                                {"board.center_m", s.board.center_W}}) {
    if (!((p - room.min).array() > 0).all() || !((room.max - p).array() > 0).all()) {
      return Status::Error(path + ": " + what + " lies outside scene.room");
    }
  }
  return s;
}

}  // namespace lvicalib::sim
