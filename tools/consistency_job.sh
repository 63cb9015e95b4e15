#!/usr/bin/env bash
# One noise draw of tools/consistency.sh: simulate SEED (of RIG, if given),
# calibrate it with --compare-individual against its truth, write
# OUT/SEED/rows.csv (tools/consistency_row.py) and delete the recording.
# Usage: tools/consistency_job.sh SEED OUT
# Environment: LVICALIB_MC_SCENARIO (the scenario file), LVICALIB_MC_RIG (a
# random-rig seed, or empty), LVICALIB_MC_DURATION (s, or empty: the
# scenario's), LVICALIB_MC_ESTIMATION (a file appended to the draw's rig YAML:
# an `estimation:` block, or empty), LVICALIB_BIN, LVICALIB_STUDY_THREADS,
# LVICALIB_CALIBRATE_ARGS (extra calibrate flags, split on spaces).
set -uo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
seed="$1"
out="$2"
scenario="${LVICALIB_MC_SCENARIO:?LVICALIB_MC_SCENARIO names the scenario}"
rig="${LVICALIB_MC_RIG:-}"
duration="${LVICALIB_MC_DURATION:-}"
estimation="${LVICALIB_MC_ESTIMATION:-}"
bin="${LVICALIB_BIN:-$here/build/lvicalib}"
dir="$out/$seed"
mkdir -p "$dir"
extra=()
[ -n "$duration" ] && extra+=(--duration "$duration")
[ -n "$rig" ] && extra+=(--random-rig "$rig")
"$bin" simulate --scenario "$scenario" --seed "$seed" --out "$dir/sim" --force --quiet \
  --threads "${LVICALIB_STUDY_THREADS:-0}" "${extra[@]}" >"$dir/simulate.log" 2>&1
sim_rc=$?
if [ $sim_rc -eq 0 ] && [ -n "$estimation" ]; then
  cat "$estimation" >>"$dir/sim/rig.yaml" || sim_rc=1
fi
cal_rc=99
if [ $sim_rc -eq 0 ]; then
  "$bin" calibrate --bag "$dir/sim/data.bag" --cam "$dir/sim/camchain.yaml" --imu "$dir/sim/imu.yaml" \
    --target "$dir/sim/target.yaml" --rig "$dir/sim/rig.yaml" --ground-truth "$dir/sim/gt.yaml" \
    --compare-individual --no-report --out "$dir/calib" --force --cache-dir none --quiet \
    --threads "${LVICALIB_STUDY_THREADS:-0}" ${LVICALIB_CALIBRATE_ARGS:-} >"$dir/calibrate.log" 2>&1
  cal_rc=$?
fi
rm -f "$dir/sim/data.bag"
/usr/bin/python3 "$here/tools/consistency_row.py" "$dir" "$seed" "$sim_rc" "$cal_rc" >"$dir/rows.csv"
