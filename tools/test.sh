#!/usr/bin/env bash
# The test command: installs what is missing, configures, builds and runs
# every test under ctest.
# Usage: tools/test.sh [--sanitize] [extra ctest args]
#   --sanitize: AddressSanitizer and UndefinedBehaviorSanitizer build
#   (-DLVICALIB_SANITIZE=ON, RelWithDebInfo) in build-sanitize/, then the
#   suite under it (ctest's label filter, e.g. -LE slow, narrows it).
set -euo pipefail
cd "$(dirname "$0")/.."

sanitize=0
if [ "${1:-}" = "--sanitize" ]; then
  sanitize=1
  shift
fi
bash tools/install_deps.sh
JOBS="$(nproc)"
if [ "$sanitize" = 1 ]; then
  BUILD_DIR="${LVICALIB_BUILD_DIR:-build-sanitize}"
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLVICALIB_SANITIZE=ON
  # Leaks are reported at exit by LeakSanitizer; UB aborts (-fno-sanitize-recover).
  export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
  # Third-party caches only (tools/lsan.supp says which and why).
  export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$(pwd)/tools/lsan.supp:print_suppressions=0}"
  export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
else
  BUILD_DIR="${LVICALIB_BUILD_DIR:-build}"
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$BUILD_DIR" -j"$JOBS"
cd "$BUILD_DIR"
ctest --output-on-failure -j"$JOBS" "$@"
