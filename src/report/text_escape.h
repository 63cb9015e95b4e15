// Escaping user strings (paths, topics, frame ids, the run's notes) for the
// files the report module writes (internal to lvicalib_report).
#pragma once

#include <cstdio>
#include <string>

namespace lvicalib::internal {

/// A YAML double-quoted scalar: '"' and '\' escaped, control characters as
/// \xNN, so that any string stays one scalar.
inline std::string YamlDoubleQuoted(const std::string& s) {
  std::string q = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      q += '\\';
      q += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", c);
      q += buf;
    } else {
      q += static_cast<char>(c);
    }
  }
  return q + "\"";
}

/// Text for XML and HTML, in an element or an attribute.
inline std::string XmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace lvicalib::internal
