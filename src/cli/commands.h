// The lvicalib subcommands. Each lives in its own src/cli/<name>_command.cc,
// defines its own gflags there (shared ones are in common_flags.cc), and is
// listed in commands.cc with the flags it takes: a flag of another command
// is refused, and --help lists exactly these.
#pragma once

#include <string>
#include <vector>

namespace lvicalib::cli {

/// Exit code of a calibration that wrote its results but failed a quality
/// check (0: success, 1: refused or failed, nothing written).
inline constexpr int kExitSuspect = 3;

struct Command {
  const char* name;
  const char* summary;
  const char* usage;      ///< one line of arguments
  std::vector<std::string> flags;  ///< the flags it takes (besides --quiet, --verbose and glog's)
  int (*run)();           ///< after flags are parsed; returns the exit code
  /// The flag that a single argument without "--" sets, if any (report's
  /// RESULTS_DIR), e.g. "results".
  const char* positional_flag = nullptr;
};

const std::vector<Command>& Commands();

/// Runs `lvicalib <argv...>`: dispatch, help, flag parsing and ownership checks.
int Main(int argc, char** argv);

}  // namespace lvicalib::cli
