#include "lvicalib/config/imu_config.h"

#include "yaml_fields.h"

namespace lvicalib {

StatusOr<ImuConfig> LoadImuConfig(const std::string& path) {
  auto root = internal::YamlField::LoadFile(path);
  if (!root.ok()) return root.status();
  internal::YamlField node = *root;
  if (!node.Has("rostopic") && node.Has("imu0")) {
    node = *node.Child("imu0");
  }
  ImuConfig c;
  c.path = path;
  LVICALIB_RETURN_IF_ERROR(node.GetKey("rostopic", &c.rostopic));
  if (c.rostopic.empty() || c.rostopic[0] != '/') {
    return node.Child("rostopic")->Error("should be a topic name starting with '/', but is '" +
                                         c.rostopic + "'");
  }
  struct Positive {
    const char* key;
    double* value;
  };
  const Positive values[] = {
      {"update_rate", &c.update_rate_hz},
      {"accelerometer_noise_density", &c.accelerometer_noise_density},
      {"accelerometer_random_walk", &c.accelerometer_random_walk},
      {"gyroscope_noise_density", &c.gyroscope_noise_density},
      {"gyroscope_random_walk", &c.gyroscope_random_walk},
  };
  for (const auto& v : values) {
    LVICALIB_RETURN_IF_ERROR(node.GetKey(v.key, v.value));
    if (!(*v.value > 0.0)) {
      return node.Child(v.key)->Error("should be positive, but is " + std::to_string(*v.value));
    }
  }
  return c;
}

}  // namespace lvicalib
