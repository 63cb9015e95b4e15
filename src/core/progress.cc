#include "lvicalib/progress.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>

namespace lvicalib {
namespace {
std::atomic<bool> g_quiet{false};
}  // namespace

bool Progress::DefaultEnabled() { return !g_quiet.load() && isatty(STDERR_FILENO) == 1; }
void Progress::SetQuiet(bool quiet) { g_quiet.store(quiet); }

Progress::Progress(std::string stage, int64_t total, bool enabled)
    : stage_(std::move(stage)),
      total_(total),
      enabled_(enabled),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { Finish(); }

void Progress::Update(int64_t count) {
  count_ = count;
  if (!enabled_ || finished_) {
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(100)) {
    return;
  }
  last_draw_ = now;
  Draw(false);
}

void Progress::Finish() {
  if (!enabled_ || finished_) {
    return;
  }
  finished_ = true;
  Draw(true);
}

void Progress::Draw(bool final_line) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  char line[256];
  if (final_line) {
    std::snprintf(line, sizeof(line), "%-24s %lld done in %.1f s", stage_.c_str(),
                  static_cast<long long>(count_), elapsed);
  } else if (total_ > 0) {
    const double frac = static_cast<double>(count_) / static_cast<double>(total_);
    const double eta = frac > 0 ? elapsed * (1.0 - frac) / frac : 0.0;
    std::snprintf(line, sizeof(line), "%-24s %lld/%lld  %5.1f%%  ETA %.0f s", stage_.c_str(),
                  static_cast<long long>(count_), static_cast<long long>(total_), 100.0 * frac,
                  eta);
  } else {
    std::snprintf(line, sizeof(line), "%-24s %lld  %.1f s", stage_.c_str(),
                  static_cast<long long>(count_), elapsed);
  }
  std::fprintf(stderr, "\r\033[K%s%s", line, final_line ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace lvicalib
