// Shared by the libFuzzer targets of fuzz/: quiet logging and a per-process
// scratch file for the parsers that take a path.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "lvicalib/logging.h"

namespace lvicalib::fuzz {

/// Errors only: a parser's warnings on every input would cost more than the
/// parse.
inline void QuietLogging() {
  FLAGS_minloglevel = 3;
  FLAGS_logtostderr = true;
}

/// A scratch folder of this process, on tmpfs when there is one.
inline const std::string& ScratchDir() {
  static const std::string dir = [] {
    const std::string base = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
    const std::string d = base + "/lvicalib-fuzz-" + std::to_string(getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// Writes `size` bytes to ScratchDir()/name and returns the path.
inline std::string WriteScratch(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = ScratchDir() + "/" + name;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();  // the scratch folder itself is broken: not the input's fault
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace lvicalib::fuzz
