// Where glog's lines go. The terminal shows what a user reads: the stages'
// progress (count, ETA), the notes and the table on stdout, and warnings and
// errors in words ("warning: ..."), without glog's prefix. Every line,
// INFO included and with glog's prefix, goes to the run's log file,
// <out>/lvicalib.log, once the output folder is ready (lines logged before
// are kept and written first); the file is kept when the run wrote its
// results. --verbose prints the INFO lines on the terminal too. glog's own
// --logtostderr keeps glog's raw output instead.
#pragma once

#include <string>

#include "lvicalib/status.h"

namespace lvicalib::cli {

/// Installs the routing; called once, before the command runs.
void RouteLogs(bool verbose);

/// Starts writing the log for `path`, under a temporary name (like every
/// output: lvicalib/output_files.h); the error names the file.
Status LogToFile(const std::string& path);

/// At the end of a command: a run that wrote its results (exit 0, or 3 for
/// suspect) moves its log into place; any other ending removes it, so that
/// a refused run writes nothing (its error is on the terminal; --verbose
/// shows the log's lines there).
Status FinishLog(bool results_written);

/// The log file's name inside an output folder.
inline constexpr char kLogFileName[] = "lvicalib.log";

}  // namespace lvicalib::cli
