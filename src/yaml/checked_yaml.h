// Reading a YAML file that may be hostile: a size cap, then one linear pass
// over the parser's events (a key twice in a map, an alias inside the value
// its anchor names, too many values once aliases are expanded), and only then
// yaml-cpp's tree. Internal to the libraries that read YAML: the
// configuration loaders (lvicalib_config), the rosbag2 reader (lvicalib_io)
// and the report (lvicalib_report). Every error starts with the file's path.
#pragma once

#include <cstdint>
#include <string>

#include <yaml-cpp/yaml.h>

#include "lvicalib/status.h"

namespace lvicalib::internal {

/// Checks the first document of `text` (the one YAML::Load reads) without
/// expanding aliases, in time linear in the text:
///  - a map that lists a scalar key twice (yaml-cpp keeps both and answers
///    lookups with the first, so the second would be silently ignored);
///  - an alias to a value that is not complete yet (`&a [x, *a]`): the value
///    would contain itself, and the loaders expect a tree;
///  - more than 100,000 values with aliases expanded (checked_yaml.cc says
///    how that cap was chosen).
/// An error reads "path: key 'k' (line 3) appears twice in the same map; ...".
/// A syntax error throws YAML::ParserException, as YAML::Load does.
Status CheckYamlKeysAndAliases(const std::string& path, const std::string& text);

/// Reads `path`, a regular file of at most `max_bytes`, checks it with
/// CheckYamlKeysAndAliases and loads it. `what` names the kind of file in the
/// size refusal ("configuration file", "rosbag2 metadata.yaml"). Errors:
/// "path: no such file", "path: is a folder, not a YAML file", "path: is not a
/// regular file ...", "path: N bytes: far larger than any <what> ...",
/// "path: YAML syntax error at line L, column C: ...", and the check's.
StatusOr<YAML::Node> LoadCheckedYamlFile(const std::string& path, std::int64_t max_bytes,
                                         const std::string& what);

}  // namespace lvicalib::internal
