#include "checked_yaml.h"

#include <fstream>
#include <iterator>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <sys/stat.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

namespace lvicalib::internal {
namespace {

// The most YAML values a file may hold once its aliases are expanded.
// Kalibr's camchain, imu and target files, the rig file and lvicalib's own
// results.yaml have well under a thousand, a rosbag2 metadata.yaml about 20
// per topic and per split file; a hundred times more than the largest
// legitimate file still loads in milliseconds, while a billion-laughs file
// stops here.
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
                    target.name + "' names, so that value would contain itself (a cycle); the "
                    "file must be a tree"};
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
                    " YAML values once aliases are expanded: far more than any file lvicalib "
                    "reads has (an alias bomb?)"};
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

}  // namespace

Status CheckYamlKeysAndAliases(const std::string& path, const std::string& text) {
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

StatusOr<YAML::Node> LoadCheckedYamlFile(const std::string& path, std::int64_t max_bytes,
                                         const std::string& what) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return Status::Error(path + ": no such file");
  if (S_ISDIR(st.st_mode)) return Status::Error(path + ": is a folder, not a YAML file");
  if (!S_ISREG(st.st_mode)) return Status::Error(path + ": is not a regular file (a FIFO, socket or device)");
  if (static_cast<std::int64_t>(st.st_size) > max_bytes) {
    return Status::Error(path + ": " + std::to_string(st.st_size) + " bytes: far larger than any " + what +
                         " (at most " + std::to_string(max_bytes) + " bytes are read)");
  }
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Status::Error(path + ": cannot be opened for reading");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // Checked on the parser's events first, so that a cycle or an alias
    // bomb is refused before yaml-cpp's tree is walked by anyone.
    LVICALIB_RETURN_IF_ERROR(CheckYamlKeysAndAliases(path, text));
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    return Status::Error(path + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                         ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  } catch (const YAML::Exception& e) {
    return Status::Error(path + ": cannot read YAML: " + e.what());
  }
}

}  // namespace lvicalib::internal
