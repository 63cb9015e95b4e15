#!/usr/bin/env bash
# The main job on the embedded default: installs what is missing, builds,
# simulates the default suite (configs/sim/paper_suite.yaml, 60 s, ~7 GB),
# summarises the recording as a calibration would read it, and runs the
# camera front-end on it (board corners and poses in every frame).
# Usage: tools/demo.sh [OUT_DIR] [extra simulate flags, e.g. --duration 15]
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="out/paper_suite"
if [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; then
  OUT="$1"
  shift
fi

bash tools/install_deps.sh
BUILD_DIR="${LVICALIB_BUILD_DIR:-build}"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD_DIR" -j"$(nproc)" --target lvicalib

"$BUILD_DIR/lvicalib" simulate --scenario configs/sim/paper_suite.yaml --out "$OUT" "$@"
"$BUILD_DIR/lvicalib" info --bag "$OUT/data.bag" --cam "$OUT/camchain.yaml" \
  --imu "$OUT/imu.yaml" --rig "$OUT/rig.yaml"
"$BUILD_DIR/lvicalib" detect --bag "$OUT/data.bag" --cam "$OUT/camchain.yaml" \
  --target "$OUT/target.yaml" --out "$OUT/detect"
echo
echo "Ground truth of the recording: $OUT/gt.yaml; detections: $OUT/detect/"
