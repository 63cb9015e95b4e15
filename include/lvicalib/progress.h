// Progress of long stages on a terminal: "stage  n/total  pct  ETA". Quiet
// when stderr is not a TTY or when disabled (--quiet).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace lvicalib {

class Progress {
 public:
  /// `total` <= 0 means unknown (no percentage or ETA).
  Progress(std::string stage, int64_t total, bool enabled = DefaultEnabled());
  ~Progress();
  /// Sets the count; redraws at most ~10 times a second.
  void Update(int64_t count);
  void Increment() { Update(count_ + 1); }
  /// Prints the final line (count and elapsed time) and stops redrawing.
  void Finish();

  /// True when stderr is a terminal and SetQuiet(true) was not called.
  static bool DefaultEnabled();
  /// Global switch set once by the CLI from --quiet.
  static void SetQuiet(bool quiet);

 private:
  void Draw(bool final_line);
  std::string stage_;
  int64_t total_;
  int64_t count_ = 0;
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace lvicalib
