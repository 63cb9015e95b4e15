#include "yaml_fields.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include <sys/stat.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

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

// The most YAML values a configuration file may hold once its aliases are
// expanded. Kalibr's camchain, imu and target files and the rig file have
// well under a thousand; a hundred times more than the largest legitimate
// file still loads in milliseconds, while a billion-laughs file stops here.
constexpr size_t kMaxExpandedValues = 100000;

// Walks the parser's events once, in file order, without expanding aliases:
//  - a map that lists a scalar key twice is an error (yaml-cpp keeps both and
//    answers lookups with the first, so the second would be silently ignored);
//  - an alias to a value that is not yet complete (`&a [x, *a]`) is an error:
//    the value would contain itself, and a configuration is a tree;
//  - the expanded size (an alias counts as many values as its anchor holds)
//    is summed per value, and more than kMaxExpandedValues is an error.
// Each event costs O(1) (a key costs one hash), so the check is linear in
// the file, whatever its aliases; the loaders that read the tree afterwards
// see at most kMaxExpandedValues values and no cycle.
class KeysAndAliasesChecker : public YAML::EventHandler {
 public:
  // Thrown from an event to stop the parser at the first problem.
  struct Failure {
    std::string message;
  };

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnAnchor(const YAML::Mark&, const std::string& name) override { pending_anchor_name_ = name; }

  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    BeginValue(mark, nullptr);
    DefineAnchor(anchor, /*complete=*/true, nullptr);
    AddToParent(1);
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string& value) override {
    BeginValue(mark, &value);
    DefineAnchor(anchor, /*complete=*/true, &value);
    AddToParent(1);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    const auto it = anchors_.find(anchor);
    if (it == anchors_.end()) throw Failure{AtLine(mark) + "an alias to an anchor not defined before it"};
    const Anchor& target = it->second;
    if (!target.complete) {
      throw Failure{"alias '*" + target.name + "' " + AtLine(mark) + "is inside the value its anchor '&" +
                    target.name + "' names, so that value would contain itself (a cycle); a "
                    "configuration file must be a tree"};
    }
    BeginValue(mark, target.is_scalar ? &target.scalar : nullptr);
    AddToParent(target.expanded_values);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    Open(mark, anchor, /*is_map=*/false);
  }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    Open(mark, anchor, /*is_map=*/true);
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapEnd() override { Close(); }

 private:
  struct Anchor {
    std::string name;
    bool complete = false;
    size_t expanded_values = 0;
    bool is_scalar = false;
    std::string scalar;
  };
  struct Container {
    bool is_map = false;
    bool next_is_key = true;      // maps alternate key, value, key, ...
    size_t expanded_values = 1;   // this value and all below it, aliases expanded
    YAML::anchor_t anchor = YAML::NullAnchor;
    std::unordered_set<std::string> keys;
  };

  static std::string AtLine(const YAML::Mark& mark) {
    return mark.line >= 0 ? "(line " + std::to_string(mark.line + 1) + ") " : std::string();
  }

  // A value starts inside the innermost container; in a map every other
  // value is a key, and a scalar key seen before in that map is an error.
  void BeginValue(const YAML::Mark& mark, const std::string* scalar) {
    if (open_.empty() || !open_.back().is_map) return;
    Container& map = open_.back();
    const bool is_key = map.next_is_key;
    map.next_is_key = !map.next_is_key;
    if (!is_key || scalar == nullptr || scalar->empty()) return;
    if (!map.keys.insert(*scalar).second) {
      throw Failure{"key '" + *scalar + "' " + AtLine(mark) +
                    "appears twice in the same map; only one value can hold"};
    }
  }

  void DefineAnchor(YAML::anchor_t anchor, bool complete, const std::string* scalar) {
    if (anchor == YAML::NullAnchor) return;
    Anchor& a = anchors_[anchor];  // a redefined name gets a new id from the parser
    a.name = pending_anchor_name_;
    a.complete = complete;
    a.expanded_values = 1;
    a.is_scalar = scalar != nullptr;
    if (scalar != nullptr) a.scalar = *scalar;
  }

  void AddToParent(size_t values) {
    size_t& total = open_.empty() ? document_values_ : open_.back().expanded_values;
    total += values;  // both terms are at most kMaxExpandedValues: no overflow
    if (total > kMaxExpandedValues) {
      throw Failure{"more than " + std::to_string(kMaxExpandedValues) +
                    " YAML values once aliases are expanded: far more than any configuration "
                    "file has (an alias bomb?)"};
    }
  }

  void Open(const YAML::Mark& mark, YAML::anchor_t anchor, bool is_map) {
    BeginValue(mark, nullptr);
    DefineAnchor(anchor, /*complete=*/false, nullptr);
    Container c;
    c.is_map = is_map;
    c.anchor = anchor;
    open_.push_back(std::move(c));
  }

  void Close() {
    const Container done = std::move(open_.back());
    open_.pop_back();
    if (done.anchor != YAML::NullAnchor) {
      Anchor& a = anchors_[done.anchor];
      a.complete = true;
      a.expanded_values = done.expanded_values;
    }
    AddToParent(done.expanded_values);
  }

  std::vector<Container> open_;
  std::unordered_map<YAML::anchor_t, Anchor> anchors_;
  std::string pending_anchor_name_;
  size_t document_values_ = 0;
};

// Runs KeysAndAliasesChecker over the first document of `text` (the one
// YAML::Load reads). Syntax errors throw YAML::ParserException as Load does.
Status CheckKeysAndAliases(const std::string& path, const std::string& text) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  KeysAndAliasesChecker checker;
  try {
    parser.HandleNextDocument(checker);
  } catch (const KeysAndAliasesChecker::Failure& f) {
    return Status::Error(path + ": " + f.message);
  }
  return Status::Ok();
}

}  // namespace

StatusOr<YamlField> YamlField::LoadFile(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return Status::Error(path + ": no such file");
  if (S_ISDIR(st.st_mode)) return Status::Error(path + ": is a folder, not a YAML file");
  if (!S_ISREG(st.st_mode)) return Status::Error(path + ": is not a regular file (a FIFO, socket or device)");
  // Kalibr's camchain, imu and target files and the rig YAML are a few KB;
  // 4 MiB is a thousand times that, and keeps a runaway file (the outside
  // probe: 50 MB, 19 s and 3.7 GB in yaml-cpp) from being parsed at all.
  constexpr off_t kMaxConfigBytes = 4 << 20;
  if (st.st_size > kMaxConfigBytes) {
    return Status::Error(path + ": " + std::to_string(st.st_size) + " bytes: far larger than any configuration "
                         "file (at most " + std::to_string(kMaxConfigBytes) + " bytes are read)");
  }
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Status::Error(path + ": cannot be opened for reading");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // Checked on the parser's events first, so that a cycle or an alias
    // bomb is refused before yaml-cpp's tree is walked by anyone.
    LVICALIB_RETURN_IF_ERROR(CheckKeysAndAliases(path, text));
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) {
      return Status::Error(path + ": should be a YAML map of keys, but is " + Describe(root));
    }
    return YamlField(path, "", root);
  } catch (const YAML::ParserException& e) {
    return Status::Error(path + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                         ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  } catch (const YAML::Exception& e) {
    return Status::Error(path + ": cannot read YAML: " + e.what());
  }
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
