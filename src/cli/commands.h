// The lvicalib subcommands. Each lives in its own src/cli/<name>_command.cc,
// defines its gflags there (and only there), and is listed in commands.cc.
#pragma once

#include <string>
#include <vector>

namespace lvicalib::cli {

struct Command {
  const char* name;
  const char* summary;
  const char* usage;      ///< one line of arguments
  const char* flag_file;  ///< the source file whose flags belong to this command
  int (*run)();           ///< after flags are parsed; returns the exit code
};

const std::vector<Command>& Commands();

/// Runs `lvicalib <argv...>`: dispatch, help, flag parsing and ownership checks.
int Main(int argc, char** argv);

}  // namespace lvicalib::cli
