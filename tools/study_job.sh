#!/usr/bin/env bash
# One job of the random-rig study (tools/study.sh): simulate the rig of SEED,
# calibrate it (joint, no guess) against its ground truth, write OUT/SEED/row.csv
# (tools/study_row.py) and delete the bag.
# Usage: tools/study_job.sh SEED OUT [DURATION_S]
# Environment: LVICALIB_BIN (default build/lvicalib), LVICALIB_SCENARIO (the base
# scenario: room and motion; default configs/sim/paper_suite.yaml),
# LVICALIB_CALIBRATE_ARGS (extra calibrate flags, split on spaces, e.g.
# "--plane-noise coupled"), LVICALIB_STUDY_THREADS (threads for simulate and
# calibrate; tools/study.sh sets the job's share of the cores; 0: all).
set -uo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
seed="$1"
out="$2"
duration="${3:-}"
bin="${LVICALIB_BIN:-$here/build/lvicalib}"
base="${LVICALIB_SCENARIO:-$here/configs/sim/paper_suite.yaml}"
dir="$out/$seed"
mkdir -p "$dir"
extra=()
[ -n "$duration" ] && extra=(--duration "$duration")
"$bin" simulate --scenario "$base" --random-rig "$seed" --out "$dir/sim" --force --quiet \
  --threads "${LVICALIB_STUDY_THREADS:-0}" "${extra[@]}" >"$dir/simulate.log" 2>&1
sim_rc=$?
cal_rc=99
if [ $sim_rc -eq 0 ]; then
  cal_start=$(date +%s%N)
  "$bin" calibrate --bag "$dir/sim/data.bag" --cam "$dir/sim/camchain.yaml" --imu "$dir/sim/imu.yaml" \
    --target "$dir/sim/target.yaml" --rig "$dir/sim/rig.yaml" --ground-truth "$dir/sim/gt.yaml" \
    --out "$dir/calib" --force --cache-dir none --quiet --threads "${LVICALIB_STUDY_THREADS:-0}" \
    ${LVICALIB_CALIBRATE_ARGS:-} >"$dir/calibrate.log" 2>&1
  cal_rc=$?
  cal_end=$(date +%s%N)
  /usr/bin/python3 -c "print(($cal_end - $cal_start) / 1e9)" >"$dir/calibrate_wall_s"
fi
rm -f "$dir/sim/data.bag"
/usr/bin/python3 "$here/tools/study_row.py" "$dir" "$sim_rc" "$cal_rc" >"$dir/row.csv"
