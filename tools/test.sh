#!/usr/bin/env bash
# The test command: installs what is missing, configures, builds and runs
# every test under ctest. Usage: tools/test.sh [extra ctest args]
set -euo pipefail
cd "$(dirname "$0")/.."

bash tools/install_deps.sh
BUILD_DIR="${LVICALIB_BUILD_DIR:-build}"
JOBS="$(nproc)"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j"$JOBS"
cd "$BUILD_DIR"
ctest --output-on-failure -j"$JOBS" "$@"
