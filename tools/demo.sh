#!/usr/bin/env bash
# The main job on the embedded default: installs what is missing, builds,
# simulates the default suite (configs/sim/paper_suite.yaml, 60 s, ~7 GB),
# summarises the recording, calibrates it from no initial guess in the joint
# mode beside the individual ones, and prints the side-by-side table with the
# errors against the simulator's ground truth. Results in OUT_DIR/calib/.
# Usage: tools/demo.sh [OUT_DIR] [extra simulate flags, e.g. --duration 20]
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

"$BUILD_DIR/lvicalib" simulate --scenario configs/sim/paper_suite.yaml --out "$OUT" --force "$@"
"$BUILD_DIR/lvicalib" info --bag "$OUT/data.bag" --cam "$OUT/camchain.yaml" \
  --imu "$OUT/imu.yaml" --rig "$OUT/rig.yaml"
"$BUILD_DIR/lvicalib" calibrate --bag "$OUT/data.bag" --cam "$OUT/camchain.yaml" \
  --imu "$OUT/imu.yaml" --target "$OUT/target.yaml" --rig "$OUT/rig.yaml" \
  --compare-individual --ground-truth "$OUT/gt.yaml" --out "$OUT/calib" --force
echo
echo "Ground truth of the recording: $OUT/gt.yaml; calibration: $OUT/calib/results.yaml; report: $OUT/calib/report.html, $OUT/calib/report.pdf"
