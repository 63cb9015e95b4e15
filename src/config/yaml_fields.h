// Typed, validated access to YAML nodes with messages that name the file, the
// key path and the line (internal to lvicalib_config; yaml-cpp stays here).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "lvicalib/lie.h"
#include "lvicalib/status.h"

namespace lvicalib::internal {

class YamlField {
 public:
  /// Loads a file; errors name the file and the parse position.
  static StatusOr<YamlField> LoadFile(const std::string& path);

  YamlField(std::string file, std::string key_path, YAML::Node node)
      : file_(std::move(file)), key_path_(std::move(key_path)), node_(std::move(node)) {}

  bool IsMap() const { return node_.IsMap(); }
  bool Has(const std::string& key) const;
  /// The child `key`; an error "file: missing key 'a.b'" when absent.
  StatusOr<YamlField> Child(const std::string& key) const;
  /// Keys of a map, in file order.
  std::vector<std::string> Keys() const;
  /// Fails naming the first key of this map not in `known`.
  Status CheckKnownKeys(const std::vector<std::string>& known) const;

  Status Get(std::string* out) const;
  Status Get(double* out) const;
  Status Get(int* out) const;
  Status Get(bool* out) const;
  /// A sequence of numbers; `expected_size` < 0 accepts any length;
  /// `shape` is shown in the message, e.g. "[fu, fv, pu, pv]".
  Status Get(std::vector<double>* out, int expected_size, const std::string& shape) const;
  /// A 4x4 matrix as a sequence of 4 rows of 4 numbers.
  Status Get(Eigen::Matrix4d* out) const;

  /// A rigid transform as a 4x4 matrix: last row [0 0 0 1] and an
  /// orthonormal rotation (|R^T R - I| < 1e-6, det +1) are checked.
  Status Get(Pose* out) const;

  /// Convenience: Child(key) then Get(out).
  template <typename T>
  Status GetKey(const std::string& key, T* out) const {
    auto child = Child(key);
    if (!child.ok()) return child.status();
    return child->Get(out);
  }
  Status GetKey(const std::string& key, std::vector<double>* out, int size,
                const std::string& shape) const {
    auto child = Child(key);
    if (!child.ok()) return child.status();
    return child->Get(out, size, shape);
  }

  /// "file: key 'a.b' (line 3): <message>".
  Status Error(const std::string& message) const;
  const std::string& file() const { return file_; }
  const std::string& key_path() const { return key_path_; }
  const YAML::Node& node() const { return node_; }

 private:
  std::string file_;
  std::string key_path_;
  YAML::Node node_;
};

}  // namespace lvicalib::internal
