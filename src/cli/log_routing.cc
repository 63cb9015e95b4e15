#include "log_routing.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "lvicalib/logging.h"
#include "lvicalib/output_files.h"

namespace lvicalib::cli {
namespace {

// Sends each line to the terminal in words and to the log file as glog
// writes it. glog holds its own lock while send() runs, and send() must not
// log; the mutex guards the file and the lines kept before it opened.
class Router : public google::LogSink {
 public:
  explicit Router(bool verbose) : verbose_(verbose), tty_(isatty(STDERR_FILENO) == 1) {}

  void send(google::LogSeverity severity, const char* /*full_filename*/, const char* base_filename, int line,
            const google::LogMessageTime& time, const char* message, size_t message_len) override {
    const std::string full = ToString(severity, base_filename, line, time, message, message_len);
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (file_ != nullptr) {
        std::fprintf(file_, "%s\n", full.c_str());
        std::fflush(file_);
      } else if (kept_.size() < kMaxKeptLines) {
        kept_.push_back(full);
      }
    }
    if (severity == google::GLOG_INFO && !verbose_) return;
    // Indexed by glog's severities: INFO, WARNING, ERROR, FATAL.
    static const char* const kWords[google::NUM_SEVERITIES] = {"", "warning: ", "error: ", "fatal: "};
    const char* word = severity >= 0 && severity < google::NUM_SEVERITIES ? kWords[severity] : "";
    // A progress line may be on the terminal: clear it first (it is redrawn
    // at its next update).
    std::fprintf(stderr, "%s%s%.*s\n", tty_ ? "\r\033[K" : "", word, static_cast<int>(message_len), message);
    std::fflush(stderr);
  }

  Status Open(const std::string& path) {
    auto temp = std::make_unique<TemporaryPath>(path);
    FILE* f = std::fopen(temp->path().c_str(), "w");
    if (f == nullptr) return WriteError(temp->path(), errno);
    std::lock_guard<std::mutex> lock(mu_);
    CloseLocked();
    file_ = f;
    temp_ = std::move(temp);
    for (const auto& l : kept_) std::fprintf(file_, "%s\n", l.c_str());
    kept_.clear();
    std::fflush(file_);
    return Status::Ok();
  }

  Status Finish(bool keep) {
    std::lock_guard<std::mutex> lock(mu_);
    if (temp_ == nullptr) return Status::Ok();
    const bool written = CloseLocked();
    Status st = Status::Ok();
    if (keep) st = written ? temp_->Commit() : WriteError(temp_->path(), errno);
    temp_.reset();  // removes the temporary file unless committed
    return st;
  }

 private:
  // Lines logged before the output folder is known: opening the inputs
  // logs a few; the bound only matters for a command without --out.
  static constexpr size_t kMaxKeptLines = 10000;
  const bool verbose_;
  const bool tty_;
  // Closes the file; false if a write or the close failed.
  bool CloseLocked() {
    if (file_ == nullptr) return true;
    const bool ok = std::ferror(file_) == 0 && std::fclose(file_) == 0;
    file_ = nullptr;
    return ok;
  }
  std::mutex mu_;
  FILE* file_ = nullptr;
  std::unique_ptr<TemporaryPath> temp_;
  std::vector<std::string> kept_;
};

Router* g_router = nullptr;

}  // namespace

void RouteLogs(bool verbose) {
  if (!gflags::GetCommandLineFlagInfoOrDie("logtostderr").is_default ||
      !gflags::GetCommandLineFlagInfoOrDie("alsologtostderr").is_default) {
    return;  // the user asked for glog's own output
  }
  FLAGS_logtostderr = false;
  FLAGS_alsologtostderr = false;
  FLAGS_stderrthreshold = google::NUM_SEVERITIES;  // glog itself prints nothing: the router does
  for (int s = google::GLOG_INFO; s < google::NUM_SEVERITIES; ++s) {
    google::SetLogDestination(s, "");  // and writes no files of its own (in /tmp by default)
  }
  // Never destroyed: glog may log while the process exits.
  g_router = new Router(verbose);
  google::AddLogSink(g_router);
}

Status LogToFile(const std::string& path) {
  if (g_router == nullptr) return Status::Ok();
  return g_router->Open(path);
}

Status FinishLog(bool results_written) {
  if (g_router == nullptr) return Status::Ok();
  return g_router->Finish(results_written);
}

}  // namespace lvicalib::cli
