#include "lvicalib/config/rig_config.h"

#include <cmath>

#include "lvicalib/units.h"
#include "yaml_fields.h"

namespace lvicalib {
namespace {


std::string Resolve(const std::string& rig_path, const std::string& file) {
  if (file.empty() || file[0] == '/') {
    return file;
  }
  const size_t slash = rig_path.rfind('/');
  return slash == std::string::npos ? file : rig_path.substr(0, slash + 1) + file;
}

Status LoadPrior(const internal::YamlField& node, ExtrinsicPrior* prior) {
  LVICALIB_RETURN_IF_ERROR(
      node.CheckKnownKeys({"rpy_deg", "xyz_m", "sigma_rpy_deg", "sigma_xyz_m"}));
  std::vector<double> rpy, xyz, s_rpy, s_xyz;
  LVICALIB_RETURN_IF_ERROR(node.GetKey("rpy_deg", &rpy, 3, "[roll, pitch, yaw] in degrees"));
  LVICALIB_RETURN_IF_ERROR(node.GetKey("xyz_m", &xyz, 3, "[x, y, z] in metres"));
  LVICALIB_RETURN_IF_ERROR(
      node.GetKey("sigma_rpy_deg", &s_rpy, 3, "three 1-sigma rotations in degrees"));
  LVICALIB_RETURN_IF_ERROR(
      node.GetKey("sigma_xyz_m", &s_xyz, 3, "three 1-sigma translations in metres"));
  for (int i = 0; i < 3; ++i) {
    if (!(s_rpy[i] > 0) || !(s_xyz[i] > 0)) {
      return node.Error("sigmas should be positive");
    }
    if (s_xyz[i] > 100.0) {
      return node.Child("sigma_xyz_m")->Error("a sigma over 100 m is implausible");
    }
  }
  prior->T_I_X = Pose(RotationFromRpy(rpy[0] * kRadPerDeg, rpy[1] * kRadPerDeg, rpy[2] * kRadPerDeg),
                      Vec3(xyz[0], xyz[1], xyz[2]));
  prior->sigma << s_rpy[0] * kRadPerDeg, s_rpy[1] * kRadPerDeg, s_rpy[2] * kRadPerDeg, s_xyz[0],
      s_xyz[1], s_xyz[2];
  return Status::Ok();
}

Status LoadLidar(const internal::YamlField& node, RigConfig* rig) {
  LVICALIB_RETURN_IF_ERROR(
      node.CheckKnownKeys({"topic", "time_field", "min_range_m", "max_range_m", "range_noise_m"}));
  LVICALIB_RETURN_IF_ERROR(node.GetKey("topic", &rig->lidar_topic));
  if (rig->lidar_topic.empty() || rig->lidar_topic[0] != '/') {
    return node.Child("topic")->Error("should be a topic name starting with '/'");
  }
  if (node.Has("time_field")) {
    const internal::YamlField tf = *node.Child("time_field");
    std::string text;
    if (tf.node().IsScalar() && tf.Get(&text).ok() && text == "auto") {
      rig->lidar_time = TimeFieldSpec{};
    } else {
      if (!tf.IsMap()) {
        return tf.Error("should be 'auto' or a map {name, unit, base}");
      }
      LVICALIB_RETURN_IF_ERROR(tf.CheckKnownKeys({"name", "unit", "base"}));
      LVICALIB_RETURN_IF_ERROR(tf.GetKey("name", &rig->lidar_time.name));
      if (rig->lidar_time.name.empty()) {
        return tf.Child("name")->Error("should not be empty");
      }
      std::string unit, base;
      LVICALIB_RETURN_IF_ERROR(tf.GetKey("unit", &unit));
      LVICALIB_RETURN_IF_ERROR(tf.GetKey("base", &base));
      auto u = ParseTimeUnit(unit);
      if (!u.ok()) return tf.Child("unit")->Error(u.status().message());
      auto b = ParseTimeReference(base);
      if (!b.ok()) return tf.Child("base")->Error(b.status().message());
      rig->lidar_time.unit = *u;
      rig->lidar_time.reference = *b;
    }
  }
  if (node.Has("min_range_m")) {
    LVICALIB_RETURN_IF_ERROR(node.GetKey("min_range_m", &rig->lidar_min_range_m));
  }
  if (node.Has("max_range_m")) {
    LVICALIB_RETURN_IF_ERROR(node.GetKey("max_range_m", &rig->lidar_max_range_m));
  }
  if (node.Has("range_noise_m")) {
    double noise = 0;
    LVICALIB_RETURN_IF_ERROR(node.GetKey("range_noise_m", &noise));
    if (!(noise > 0 && noise < 1.0)) {
      return node.Child("range_noise_m")
          ->Error("should be the LiDAR's 1-sigma range noise in metres (datasheet accuracy, e.g. 0.03 for a "
                  "VLP-16), within (0, 1), but is " + std::to_string(noise));
    }
    rig->lidar_range_noise_m = noise;
  }
  if (rig->lidar_min_range_m < 0 || rig->lidar_max_range_m <= rig->lidar_min_range_m) {
    return node.Error("ranges should satisfy 0 <= min_range_m < max_range_m, but are " +
                      std::to_string(rig->lidar_min_range_m) + " and " +
                      std::to_string(rig->lidar_max_range_m));
  }
  return Status::Ok();
}

Status LoadSolver(const internal::YamlField& node, SolverConfig* s) {
  LVICALIB_RETURN_IF_ERROR(node.CheckKnownKeys(
      {"max_iterations", "threads", "linear_solver", "loss", "loss_scale_px"}));
  if (node.Has("max_iterations")) {
    LVICALIB_RETURN_IF_ERROR(node.GetKey("max_iterations", &s->max_iterations));
    if (s->max_iterations < 1) return node.Child("max_iterations")->Error("should be >= 1");
  }
  if (node.Has("threads")) {
    LVICALIB_RETURN_IF_ERROR(node.GetKey("threads", &s->threads));
    if (s->threads < 0) return node.Child("threads")->Error("should be >= 0 (0: all cores)");
  }
  if (node.Has("linear_solver")) {
    LVICALIB_RETURN_IF_ERROR(node.GetKey("linear_solver", &s->linear_solver));
    if (s->linear_solver != "sparse_normal_cholesky" && s->linear_solver != "sparse_schur") {
      return node.Child("linear_solver")
          ->Error("should be sparse_normal_cholesky or sparse_schur, but is '" +
                  s->linear_solver + "'");
    }
  }
  if (node.Has("loss")) {
    LVICALIB_RETURN_IF_ERROR(node.GetKey("loss", &s->loss));
    if (s->loss != "huber" && s->loss != "cauchy" && s->loss != "none") {
      return node.Child("loss")->Error("should be huber, cauchy or none, but is '" + s->loss + "'");
    }
  }
  if (node.Has("loss_scale_px")) {
    LVICALIB_RETURN_IF_ERROR(node.GetKey("loss_scale_px", &s->loss_scale_px));
    if (!(s->loss_scale_px > 0)) return node.Child("loss_scale_px")->Error("should be positive");
  }
  return Status::Ok();
}

// The estimation: block's leaves, with their key paths below `estimation`.
// Its maps nest by section (filter:, batch:, ...); every leaf is a scalar.
Status LoadEstimation(const internal::YamlField& node, const std::string& prefix, std::vector<RigSetting>* out) {
  if (!node.IsMap()) return node.Error("should be a map of sections (filter:, batch:, ...) and values");
  for (const std::string& key : node.Keys()) {
    if (key == "(a non-scalar key)") return node.Error("has a key that is not a name");
    auto child = node.Child(key);
    if (!child.ok()) return child.status();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (child->IsMap()) {
      LVICALIB_RETURN_IF_ERROR(LoadEstimation(*child, path, out));
    } else if (child->node().IsScalar()) {
      std::string where = child->file() + ": key '" + child->key_path() + "'";
      if (child->node().Mark().line >= 0) where += " (line " + std::to_string(child->node().Mark().line + 1) + ")";
      out->push_back({path, child->node().Scalar(), where});
    } else {
      return child->Error("should be a number, true/false or a name");
    }
  }
  return Status::Ok();
}

}  // namespace

StatusOr<RigConfig> LoadRigConfig(const std::string& path) {
  auto root = internal::YamlField::LoadFile(path);
  if (!root.ok()) return root.status();
  LVICALIB_RETURN_IF_ERROR(root->CheckKnownKeys(
      {"camchain", "imu", "target", "lidar", "gravity_m_s2", "priors", "solver", "board_extent_m",
       "estimation"}));
  RigConfig rig;
  rig.path = path;
  for (auto [key, out] : {std::pair<const char*, std::string*>{"camchain", &rig.camchain_path},
                          {"imu", &rig.imu_path},
                          {"target", &rig.target_path}}) {
    if (root->Has(key)) {
      LVICALIB_RETURN_IF_ERROR(root->GetKey(key, out));
      *out = Resolve(path, *out);
    }
  }
  // A camera-IMU rig has no lidar: section (the LiDAR modes then need --lidar-topic).
  if (root->Has("lidar")) {
    auto lidar = root->Child("lidar");
    if (!lidar.ok()) return lidar.status();
    LVICALIB_RETURN_IF_ERROR(LoadLidar(*lidar, &rig));
  }
  if (root->Has("gravity_m_s2")) {
    LVICALIB_RETURN_IF_ERROR(root->GetKey("gravity_m_s2", &rig.gravity_m_s2));
    if (rig.gravity_m_s2 < 9.7 || rig.gravity_m_s2 > 9.9) {
      return root->Child("gravity_m_s2")
          ->Error("local gravity should be within 9.7 .. 9.9 m/s^2, but is " +
                  std::to_string(rig.gravity_m_s2));
    }
  }
  if (root->Has("priors")) {
    const internal::YamlField priors = *root->Child("priors");
    LVICALIB_RETURN_IF_ERROR(priors.CheckKnownKeys({"T_I_L", "T_I_C"}));
    if (priors.Has("T_I_L")) {
      ExtrinsicPrior p;
      LVICALIB_RETURN_IF_ERROR(LoadPrior(*priors.Child("T_I_L"), &p));
      rig.prior_T_I_L = p;
    }
    if (priors.Has("T_I_C")) {
      ExtrinsicPrior p;
      LVICALIB_RETURN_IF_ERROR(LoadPrior(*priors.Child("T_I_C"), &p));
      rig.prior_T_I_C = p;
    }
  }
  if (root->Has("board_extent_m")) {
    std::vector<double> e;
    LVICALIB_RETURN_IF_ERROR(root->GetKey("board_extent_m", &e, 4, "[x_min, x_max, y_min, y_max] in metres"));
    if (!(e[1] > e[0] && e[3] > e[2]) || e[1] - e[0] > 5 || e[3] - e[2] > 5) {
      return root->Child("board_extent_m")
          ->Error("should be [x_min, x_max, y_min, y_max] with x_min < x_max, y_min < y_max, under 5 m");
    }
    rig.board_extent_m = std::array<double, 4>{e[0], e[1], e[2], e[3]};
  }
  if (root->Has("solver")) {
    LVICALIB_RETURN_IF_ERROR(LoadSolver(*root->Child("solver"), &rig.solver));
  }
  if (root->Has("estimation")) {
    LVICALIB_RETURN_IF_ERROR(LoadEstimation(*root->Child("estimation"), "", &rig.estimation));
  }
  return rig;
}

}  // namespace lvicalib
