// The files a command writes: each under a temporary name until it is
// complete, then renamed into place, so that a failed or interrupted run
// leaves no partial output and an existing file is only ever replaced by a
// finished one. The temporary names are registered, and SIGINT or SIGTERM
// removes them before the process ends (InstallInterruptCleanup).
//
//   auto out = OutputFile::Create(dir + "/results.yaml");
//   if (!out.ok()) return out.status();
//   std::fprintf((*out)->stream(), ...);
//   LVICALIB_RETURN_IF_ERROR((*out)->Commit());
//
// Errors name the file and the cause (for a full disk: "No space left on
// device", with the space left on that filesystem).
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "lvicalib/status.h"

namespace lvicalib {

/// Installs the SIGINT and SIGTERM handler that removes every registered
/// temporary file, then ends the process with the same signal; ignores
/// SIGXFSZ, so that a file-size limit is a write error. Idempotent.
void InstallInterruptCleanup();

/// A temporary name beside `final_path` ("<final_path>.partial-<pid>"),
/// registered for removal on SIGINT/SIGTERM while it lives. The destructor
/// removes the temporary file unless Commit() moved it into place.
class TemporaryPath {
 public:
  explicit TemporaryPath(std::string final_path);
  ~TemporaryPath();
  TemporaryPath(const TemporaryPath&) = delete;
  TemporaryPath& operator=(const TemporaryPath&) = delete;

  /// The name to write to.
  const std::string& path() const { return temp_path_; }
  const std::string& final_path() const { return final_path_; }
  /// Renames the temporary file to the final name (replacing an existing
  /// file atomically); the error names the final path and the cause.
  Status Commit();

 private:
  std::string final_path_;
  std::string temp_path_;
  int slot_ = -1;
  bool committed_ = false;
};

/// A file written under a TemporaryPath through a stdio stream.
class OutputFile {
 public:
  static StatusOr<std::unique_ptr<OutputFile>> Create(const std::string& path);
  ~OutputFile();

  FILE* stream() { return file_; }
  /// Writes raw bytes; the error names the file and the cause.
  Status Write(const void* data, size_t bytes);
  /// Flushes, syncs and closes the stream, checking every step for errors;
  /// the file keeps its temporary name (removed if never committed). Frees
  /// the descriptor of a file that is committed later with others.
  Status Close();
  /// Close() if not yet closed, then renames the file into place.
  Status Commit();

 private:
  explicit OutputFile(const std::string& path) : temp_(path) {}
  TemporaryPath temp_;
  FILE* file_ = nullptr;
  bool closed_ = false;
};

/// Writes `contents` to `path` through an OutputFile.
Status WriteFileAtomically(const std::string& path, const std::string& contents);

/// "<path>: <cause>" for a failed write, with the space left on the
/// filesystem when the cause is a full disk or a size limit.
Status WriteError(const std::string& path, int error_number);

/// How a command takes its --out folder.
struct OutputFolderOptions {
  /// --force: accept a folder that already holds files. Only the files the
  /// command writes are replaced (each by a finished file); no other file is
  /// touched or deleted.
  bool force = false;
  /// The names the command writes, for the refusal's message.
  std::vector<std::string> own_files;
  /// Refuse when the filesystem has less space than this (bytes) available;
  /// the command's estimate of its output size. 0: no check.
  uint64_t min_free_bytes = 0;
};

/// Creates `dir` (and its parents) without a shell, refuses an existing
/// folder that is not empty unless options.force, and checks that a file can
/// be written in it and that the space asked for is available. Run at the
/// start of a command, before any work. Errors name the folder and what was
/// found (the first entries, the space left).
Status PrepareOutputFolder(const std::string& dir, const OutputFolderOptions& options);

}  // namespace lvicalib
