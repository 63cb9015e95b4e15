#include "lvicalib/output_files.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace lvicalib {
namespace {

namespace fs = std::filesystem;

// The registry the signal handler reads. Fixed storage, no allocation and
// no locks, so that the handler only calls async-signal-safe functions
// (unlink, signal, raise). A slot's state: 0 free, 1 being filled, 2 live.
constexpr int kSlots = 64;
struct Slot {
  std::atomic<int> state{0};
  char path[PATH_MAX];
};
Slot g_slots[kSlots];

int Register(const std::string& path) {
  if (path.size() + 1 > PATH_MAX) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (g_slots[i].state.compare_exchange_strong(expected, 1)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].state.store(2);
      return i;
    }
  }
  LOG_FIRST_N(WARNING, 1) << "more than " << kSlots
                          << " temporary files open at once; an interrupt may leave " << path;
  return -1;
}

void Unregister(int slot) {
  if (slot >= 0) g_slots[slot].state.store(0);
}

extern "C" void RemoveTemporariesAndExit(int sig) {
  for (auto& s : g_slots) {
    if (s.state.load() == 2) ::unlink(s.path);
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

std::string SpaceLeft(const std::string& path) {
  std::error_code ec;
  const fs::path parent = fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
  const fs::space_info info = fs::space(parent, ec);
  if (ec) return "";
  char buf[96];
  std::snprintf(buf, sizeof(buf), " (%.1f MB left on that filesystem)",
                static_cast<double>(info.available) / 1e6);
  return buf;
}

}  // namespace

void InstallInterruptCleanup() {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  struct sigaction sa;
  std::memset(&sa, 0, sizeof(sa));
  sa.sa_handler = &RemoveTemporariesAndExit;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // A file-size limit (ulimit -f) makes the write fail with EFBIG, reported
  // like a full disk, instead of killing the process.
  signal(SIGXFSZ, SIG_IGN);
}

Status WriteError(const std::string& path, int error_number) {
  std::string cause = error_number != 0 ? std::strerror(error_number) : "write failed";
  if (error_number == ENOSPC || error_number == EFBIG || error_number == EDQUOT) cause += SpaceLeft(path);
  return Status::Error(path + ": cannot write: " + cause);
}

TemporaryPath::TemporaryPath(std::string final_path)
    : final_path_(std::move(final_path)),
      temp_path_(final_path_ + ".partial-" + std::to_string(::getpid())) {
  slot_ = Register(temp_path_);
}

TemporaryPath::~TemporaryPath() {
  if (!committed_) ::unlink(temp_path_.c_str());
  Unregister(slot_);
}

Status TemporaryPath::Commit() {
  if (::rename(temp_path_.c_str(), final_path_.c_str()) != 0) {
    const int e = errno;
    return Status::Error(final_path_ + ": cannot move the finished file into place: " + std::strerror(e));
  }
  committed_ = true;
  Unregister(slot_);
  slot_ = -1;
  return Status::Ok();
}

StatusOr<std::unique_ptr<OutputFile>> OutputFile::Create(const std::string& path) {
  std::unique_ptr<OutputFile> out(new OutputFile(path));
  out->file_ = std::fopen(out->temp_.path().c_str(), "wb");
  if (out->file_ == nullptr) {
    const int e = errno;
    return Status::Error(path + ": cannot create: " + std::strerror(e));
  }
  return out;
}

OutputFile::~OutputFile() {
  if (file_ != nullptr) std::fclose(file_);
}

Status OutputFile::Write(const void* data, size_t bytes) {
  if (bytes == 0) return Status::Ok();
  if (std::fwrite(data, 1, bytes, file_) != bytes) return WriteError(temp_.final_path(), errno);
  return Status::Ok();
}

Status OutputFile::Close() {
  if (closed_) return Status::Ok();
  if (file_ == nullptr) return Status::Error(temp_.final_path() + ": already closed");
  errno = 0;
  bool ok = std::fflush(file_) == 0 && !std::ferror(file_);
  int e = errno;
  if (ok && ::fsync(::fileno(file_)) != 0) {
    ok = false;
    e = errno;
  }
  FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    e = errno;
  }
  if (!ok) return WriteError(temp_.final_path(), e);
  closed_ = true;
  return Status::Ok();
}

Status OutputFile::Commit() {
  LVICALIB_RETURN_IF_ERROR(Close());
  return temp_.Commit();
}

Status WriteFileAtomically(const std::string& path, const std::string& contents) {
  auto out = OutputFile::Create(path);
  if (!out.ok()) return out.status();
  LVICALIB_RETURN_IF_ERROR((*out)->Write(contents.data(), contents.size()));
  return (*out)->Commit();
}

Status PrepareOutputFolder(const std::string& dir, const OutputFolderOptions& options) {
  if (dir.empty()) return Status::Error("--out: the output folder is empty");
  std::error_code ec;
  const fs::path p(dir);
  const fs::file_status st = fs::status(p, ec);
  if (fs::exists(st) && !fs::is_directory(st)) {
    return Status::Error(dir + ": exists and is not a folder");
  }
  if (fs::exists(st)) {
    std::vector<std::string> entries;
    size_t count = 0;
    for (fs::directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec)) {
      if (entries.size() < 3) entries.push_back(it->path().filename().string());
      ++count;
    }
    if (ec) return Status::Error(dir + ": cannot list the folder: " + ec.message());
    if (count > 0 && !options.force) {
      std::string listed;
      for (const auto& e : entries) listed += (listed.empty() ? "" : ", ") + e;
      if (count > entries.size()) listed += ", ...";
      std::string own;
      for (const auto& o : options.own_files) own += (own.empty() ? "" : ", ") + o;
      return Status::Error(dir + ": the output folder is not empty (" + std::to_string(count) +
                           " entries: " + listed + "); choose an empty or new folder, or pass --force to "
                           "replace this command's own files (" + own + ") and keep every other file");
    }
  } else {
    fs::create_directories(p, ec);
    if (ec) return Status::Error(dir + ": cannot create the folder: " + ec.message());
  }
  // Writable? A probe file under a temporary name, removed at once.
  {
    const std::string probe = (p / ".lvicalib-write-probe").string();
    TemporaryPath tmp(probe);
    const int fd = ::open(tmp.path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
      const int e = errno;
      return Status::Error(dir + ": the folder is not writable: " + std::strerror(e));
    }
    const bool wrote = ::write(fd, "probe", 5) == 5;
    const int e = errno;
    ::close(fd);
    if (!wrote) return WriteError(dir, e);
  }
  if (options.min_free_bytes > 0) {
    const fs::space_info info = fs::space(p, ec);
    if (!ec && info.available < options.min_free_bytes) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), ": %.1f MB free on that filesystem, and the output needs about %.1f MB",
                    static_cast<double>(info.available) / 1e6, static_cast<double>(options.min_free_bytes) / 1e6);
      return Status::Error(dir + buf);
    }
  }
  return Status::Ok();
}

}  // namespace lvicalib
