#!/usr/bin/env bash
# The speed benchmark of `calibrate` (README, "Measured"): simulates the
# default suite at several durations, calibrates each in the joint mode
# (rig YAML, no initial guess), and prints one row per duration: wall time,
# its ratio to the recording's length, peak RSS, and the wall time of each
# stage from timings.yaml. The last row repeats the 60 s recording with
# --compare-individual. Bags are large (about 120 MB per second of the
# default suite): OUT needs room for the longest.
# Usage: tools/bench.sh [OUT] [durations...]    (default: 20 40 60 120)
# Needs a Release build in build/ (or LVICALIB_BIN).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-out/bench}"
shift || true
DURATIONS=("$@")
[ ${#DURATIONS[@]} -gt 0 ] || DURATIONS=(20 40 60 120)
BIN="${LVICALIB_BIN:-build/lvicalib}"
[ -x "$BIN" ] || { echo "bench.sh: no $BIN: build first (cmake --build build)" >&2; exit 1; }
mkdir -p "$OUT"

run() {  # run DURATION EXTRA_FLAGS LABEL
  local d="$1" extra="$2" label="$3" sim="$OUT/sim_$1"
  if [ ! -f "$sim/data.bag" ]; then
    "$BIN" simulate --scenario configs/sim/paper_suite.yaml --duration "$d" --out "$sim" --force --quiet >/dev/null
  fi
  local cal="$OUT/cal_${d}${label}"
  # Once to fill the detection cache and the page cache, then the timed run.
  "$BIN" calibrate --bag "$sim/data.bag" --cam "$sim/camchain.yaml" --imu "$sim/imu.yaml" \
    --target "$sim/target.yaml" --rig "$sim/rig.yaml" --out "$cal" --force --quiet $extra >/dev/null 2>&1 || true
  /usr/bin/time -f "%e %M" -o "$cal.time" "$BIN" calibrate --bag "$sim/data.bag" --cam "$sim/camchain.yaml" \
    --imu "$sim/imu.yaml" --target "$sim/target.yaml" --rig "$sim/rig.yaml" --out "$cal" --force --quiet \
    $extra >"$cal.log" 2>&1 || { echo "bench.sh: calibrate failed, see $cal.log" >&2; exit 1; }
  /usr/bin/python3 - "$d" "$label" "$cal" <<'PY'
import sys, re
d, label, cal = float(sys.argv[1]), sys.argv[2], sys.argv[3]
wall, rss_kb = open(cal + ".time").read().split()[-2:]
stages, batch = {}, {}
section = None
for line in open(cal + "/timings.yaml"):
    if line.startswith("stages_s:"):
        section = "stages"; continue
    m = re.match(r"  (\w+): ([0-9.e+-]+)", line)
    if section == "stages" and m:
        stages[m.group(1)] = float(m.group(2)); continue
    section = None
    m = re.match(r"(smoothed\w*): \{wall_s: ([0-9.e+-]+), covariance_s: ([0-9.e+-]+), rematch_s: \[([^\]]*)\], solve_s: \[([^\]]*)\]", line)
    if m:
        batch[m.group(1)] = (float(m.group(3)), [float(x) for x in m.group(4).split(",") if x.strip()],
                             [float(x) for x in m.group(5).split(",") if x.strip()])
keys = ["imu_read", "camera", "lidar_read", "lidar_init", "filter_joint", "batch_joint"]
cells = " | ".join("%.1f" % stages.get(k, 0.0) for k in keys)
cov, rem, sol = batch.get("smoothed", (0.0, [], []))
print("| %3.0f s%s | %.1f s | %.2f | %.0f MB | %s | %s | %s | %.1f |" % (
    d, label, float(wall), float(wall) / d, float(rss_kb) / 1024, cells,
    ", ".join("%.1f" % x for x in rem[1:]), ", ".join("%.1f" % x for x in sol), cov))
PY
}

echo "calibrate, joint mode, default suite (paper_suite), $(nproc) cores, $(date -u +%F):"
echo "| recording | wall | wall / length | peak RSS | IMU read | camera | LiDAR read | LiDAR init | filter | batch | re-matching per outer iteration | solves | covariance |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for d in "${DURATIONS[@]}"; do run "$d" "" ""; done
for d in "${DURATIONS[@]}"; do
  if [ "$d" = 60 ]; then run 60 "--compare-individual" " (+ individual)"; fi
done
