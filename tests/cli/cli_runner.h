// Runs the real lvicalib binary for the end-to-end tests.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace lvicalib::testing {

struct CliRun {
  int exit_code;
  std::string output;  ///< stdout and stderr
};

/// A test's own command line (fixed strings of the test, never user input).
inline CliRun RunShell(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  CliRun r{-1, ""};
  if (!pipe) return r;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof(buf), pipe)) r.output.append(buf, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline CliRun RunCli(const std::string& args) { return RunShell(std::string(LVICALIB_BINARY) + " " + args); }


}  // namespace lvicalib::testing
