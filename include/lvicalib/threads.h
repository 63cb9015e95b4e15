// How many worker threads an option's value asks for.
#pragma once

#include <algorithm>
#include <thread>

namespace lvicalib {

/// `requested` threads, or every core when it is 0 or less (at least one).
inline int WorkerThreads(int requested) {
  return requested > 0 ? requested : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

}  // namespace lvicalib
