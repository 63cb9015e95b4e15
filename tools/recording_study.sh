#!/usr/bin/env bash
# The evidence of docs/recording_guide.md: the short suite (12 s, 32-ring
# LiDAR, 800x600 camera) simulated with one thing left out of the recording
# at a time, each calibrated from no guess against its ground truth. Prints,
# per variant, the exit code, the refusal or the warnings, and the errors of
# the joint smoothed T_I_L, T_I_C and T_C_L.
# Usage: tools/recording_study.sh OUT_DIR   (about 2 minutes on 2 cores)
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/build/lvicalib"
base="$root/configs/sim/short_test.yaml"
out="${1:?usage: tools/recording_study.sh OUT_DIR}"
mkdir -p "$out"
variant() {  # name sed-expression [simulate flags...]
  local name=$1 expr=$2
  shift 2
  local d="$out/$name"
  rm -rf "$d"
  mkdir -p "$d"
  sed -e "$expr" "$base" > "$d/scenario.yaml"
  "$bin" simulate --scenario "$d/scenario.yaml" --out "$d/sim" --quiet "$@" > "$d/simulate.log" 2>&1 ||
    { echo "== $name: simulate failed"; cat "$d/simulate.log"; return; }
  local s="$d/sim"
  "$bin" calibrate --bag "$s/data.bag" --imu "$s/imu.yaml" --cam "$s/camchain.yaml" --target "$s/target.yaml" \
    --rig "$s/rig.yaml" --ground-truth "$s/gt.yaml" --out "$d/out" --quiet > "$d/calibrate.log" 2>&1
  echo "== $name: exit $?"
  grep -E "^(error|warning):|^SUSPECT|^  - " "$d/calibrate.log"
  # The smoothed rows' errors: T_I_L, T_I_C, T_C_L in the table's order.
  grep -A3 "joint smoothed" "$d/calibrate.log" | grep "error vs truth" | head -3 | sed 's/^ */  smoothed /'
  rm -f "$s/data.bag"
}
variant baseline 's/x/x/'
variant no_still_start 's/static_start_s: 2.0/static_start_s: 0.0/'
variant still_start_0.5s 's/static_start_s: 2.0/static_start_s: 0.5/'
variant no_translation 's/translation_amplitude_m: \[0.25, 0.25, 0.15\]/translation_amplitude_m: [0, 0, 0]/'
variant translation_3cm 's/translation_amplitude_m: \[0.25, 0.25, 0.15\]/translation_amplitude_m: [0.03, 0.03, 0.02]/'
variant no_roll 's/rotation_amplitude_deg: \[18, 15, 20\]/rotation_amplitude_deg: [0, 15, 20]/'
variant rotation_3deg 's/rotation_amplitude_deg: \[18, 15, 20\]/rotation_amplitude_deg: [3, 3, 3]/'
variant yaw_only 's/rotation_amplitude_deg: \[18, 15, 20\]/rotation_amplitude_deg: [0, 0, 20]/'
variant board_at_5m 's/center_m: \[3.0, 0.0, 1.4\]/center_m: [5.0, 0.0, 1.4]/'
variant duration_6s 's/x/x/' --duration 6
