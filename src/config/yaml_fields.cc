#include "yaml_fields.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "../yaml/checked_yaml.h"

namespace lvicalib::internal {
namespace {

std::string Describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "'" + n.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list of " + std::to_string(n.size());
    case YAML::NodeType::Map:
      return "a map";
    default:
      return "an undefined value";
  }
}

}  // namespace

StatusOr<YamlField> YamlField::LoadFile(const std::string& path) {
  // Kalibr's camchain, imu and target files and the rig YAML are a few KB;
  // 4 MiB is a thousand times that, and keeps a runaway file (the outside
  // probe: 50 MB, 19 s and 3.7 GB in yaml-cpp) from being parsed at all.
  constexpr std::int64_t kMaxConfigBytes = 4 << 20;
  auto root = LoadCheckedYamlFile(path, kMaxConfigBytes, "configuration file");
  if (!root.ok()) return root.status();
  if (!root->IsMap()) {
    return Status::Error(path + ": should be a YAML map of keys, but is " + Describe(*root));
  }
  return YamlField(path, "", *root);
}

Status YamlField::Error(const std::string& message) const {
  std::string where = file_;
  if (!key_path_.empty()) {
    where += ": key '" + key_path_ + "'";
  }
  const YAML::Mark mark = node_.Mark();
  if (mark.line >= 0) {
    where += " (line " + std::to_string(mark.line + 1) + ")";
  }
  return Status::Error(where + ": " + message);
}

bool YamlField::Has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

StatusOr<YamlField> YamlField::Child(const std::string& key) const {
  const std::string path = key_path_.empty() ? key : key_path_ + "." + key;
  if (!node_.IsMap()) {
    return Error("should be a map with key '" + key + "', but is " + Describe(node_));
  }
  const YAML::Node child = node_[key];
  if (!child.IsDefined() || child.IsNull()) {
    return Status::Error(file_ + ": missing key '" + path + "'");
  }
  return YamlField(file_, path, child);
}

std::vector<std::string> YamlField::Keys() const {
  std::vector<std::string> keys;
  if (node_.IsMap()) {
    for (const auto& kv : node_) {
      // A key that is itself a list or a map is never a known key.
      keys.push_back(kv.first.IsScalar() ? kv.first.Scalar() : std::string("(a non-scalar key)"));
    }
  }
  return keys;
}

Status YamlField::CheckKnownKeys(const std::vector<std::string>& known) const {
  for (const auto& key : Keys()) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      const std::string path = key_path_.empty() ? key : key_path_ + "." + key;
      return Status::Error(file_ + ": unknown key '" + path + "' (known here: " + list + ")");
    }
  }
  return Status::Ok();
}

Status YamlField::Get(std::string* out) const {
  if (!node_.IsScalar()) {
    return Error("should be a string, but is " + Describe(node_));
  }
  *out = node_.Scalar();
  return Status::Ok();
}

Status YamlField::Get(double* out) const {
  if (!node_.IsScalar()) {
    return Error("should be a number, but is " + Describe(node_));
  }
  try {
    *out = node_.as<double>();
  } catch (const YAML::Exception&) {
    return Error("should be a number, but is " + Describe(node_));
  }
  if (!std::isfinite(*out)) {
    return Error("should be a finite number, but is " + Describe(node_));
  }
  return Status::Ok();
}

Status YamlField::Get(int* out) const {
  if (!node_.IsScalar()) {
    return Error("should be an integer, but is " + Describe(node_));
  }
  try {
    *out = node_.as<int>();
  } catch (const YAML::Exception&) {
    return Error("should be an integer, but is " + Describe(node_));
  }
  return Status::Ok();
}

Status YamlField::Get(bool* out) const {
  if (!node_.IsScalar()) {
    return Error("should be true or false, but is " + Describe(node_));
  }
  try {
    *out = node_.as<bool>();
  } catch (const YAML::Exception&) {
    return Error("should be true or false, but is " + Describe(node_));
  }
  return Status::Ok();
}

Status YamlField::Get(std::vector<double>* out, int expected_size,
                      const std::string& shape) const {
  const std::string want = shape.empty() ? "a list of numbers" : shape;
  if (!node_.IsSequence()) {
    return Error("should be " + want + ", but is " + Describe(node_));
  }
  if (expected_size >= 0 && static_cast<int>(node_.size()) != expected_size) {
    return Error("should be " + want + ", but got " + std::to_string(node_.size()) + " values");
  }
  out->clear();
  for (size_t i = 0; i < node_.size(); ++i) {
    const YAML::Node v = node_[i];
    double x = 0.0;
    bool ok = v.IsScalar();
    if (ok) {
      try {
        x = v.as<double>();
      } catch (const YAML::Exception&) {
        ok = false;
      }
    }
    if (!ok || !std::isfinite(x)) {
      return Error("element " + std::to_string(i) + " should be a finite number, but is " +
                   Describe(v));
    }
    out->push_back(x);
  }
  return Status::Ok();
}

Status YamlField::Get(Eigen::Matrix4d* out) const {
  if (!node_.IsSequence() || node_.size() != 4) {
    return Error("should be a 4x4 matrix (4 rows of 4 numbers), but is " + Describe(node_));
  }
  for (int r = 0; r < 4; ++r) {
    YamlField row(file_, key_path_ + "[" + std::to_string(r) + "]", node_[r]);
    std::vector<double> values;
    LVICALIB_RETURN_IF_ERROR(row.Get(&values, 4, "a row of 4 numbers"));
    for (int c = 0; c < 4; ++c) {
      (*out)(r, c) = values[c];
    }
  }
  return Status::Ok();
}

Status YamlField::Get(Pose* out) const {
  Eigen::Matrix4d M;
  LVICALIB_RETURN_IF_ERROR(Get(&M));
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    return Error("the last row of a rigid transform should be [0, 0, 0, 1]");
  }
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (ortho > 1e-6 || R.determinant() < 0.0) {
    return Error("the rotation part is not a rotation (|R^T R - I| = " + std::to_string(ortho) +
                 ", det = " + std::to_string(R.determinant()) + ")");
  }
  *out = Pose::FromMatrix(M);
  return Status::Ok();
}

}  // namespace lvicalib::internal
