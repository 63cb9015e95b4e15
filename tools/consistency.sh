#!/usr/bin/env bash
# Consistency of the reported covariances by Monte Carlo: one rig and one
# motion (a scenario, or a random rig drawn into it), N noise draws (simulate
# --seed 1..N), each calibrated with --compare-individual against its truth
# as an independent job through GNU parallel. Writes OUT/runs.csv (one row
# per draw, mode and estimator: tools/consistency_row.py) and prints the
# summary (tools/consistency_summary.py): the mean NEES of each mode and
# estimator against its two-sided 95 % chi-square band, and the share of
# each DoF inside 3 sigma. Exit code 1 when a mean NEES is outside its band
# and --check is given.
# Usage: tools/consistency.sh N [OUT] [--scenario FILE] [--random-rig R] [--duration S] [--jobs J]
#                            [--calibrate-args "ARGS"] [--estimation FILE] [--check]
#   --estimation FILE: an `estimation:` block (README, rig YAML) appended to
#   every draw's rig YAML, to compare noise models on the same draws.
#   OUT defaults to out/consistency; FILE to configs/sim/short_test.yaml; J
#   to the number of cores. Installs what it needs and builds first unless
#   LVICALIB_BIN names the binary.
set -euo pipefail
cd "$(dirname "$0")/.."
here="$(pwd)"
n="${1:?usage: tools/consistency.sh N [OUT] [--scenario FILE] [--random-rig R] [--duration S] [--jobs J] [--calibrate-args ARGS] [--check]}"
shift
out="out/consistency"
if [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; then
  out="$1"
  shift
fi
scenario="configs/sim/short_test.yaml"
rig=""
duration=""
jobs="$(nproc)"
check=()
calibrate_args=""
estimation=""
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario="$2"; shift 2 ;;
    --random-rig) rig="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --calibrate-args) calibrate_args="$2"; shift 2 ;;
    --estimation) estimation="$2"; shift 2 ;;
    --check) check=(--check); shift ;;
    *) echo "tools/consistency.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
case "$n" in ''|*[!0-9]*|0) echo "tools/consistency.sh: N should be a whole number above 0, but is '$n'" >&2; exit 2 ;; esac
case "$jobs" in ''|*[!0-9]*|0) echo "tools/consistency.sh: --jobs should be a whole number above 0, but is '$jobs'" >&2; exit 2 ;; esac
case "$rig" in *[!0-9]*) echo "tools/consistency.sh: --random-rig should be a whole number, but is '$rig'" >&2; exit 2 ;; esac
[ -f "$scenario" ] || { echo "tools/consistency.sh: no scenario file '$scenario'" >&2; exit 2; }
scenario="$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")"
if [ -n "$estimation" ]; then
  [ -f "$estimation" ] || { echo "tools/consistency.sh: no estimation file '$estimation'" >&2; exit 2; }
  estimation="$(cd "$(dirname "$estimation")" && pwd)/$(basename "$estimation")"
fi
if [ -z "${LVICALIB_BIN:-}" ]; then
  bash tools/install_deps.sh
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build -j"$(nproc)" --target lvicalib
  export LVICALIB_BIN="$here/build/lvicalib"
fi
mkdir -p "$out"
out="$(cd "$out" && pwd)"
threads=$(( $(nproc) / jobs ))
[ "$threads" -ge 1 ] || threads=1
export LVICALIB_STUDY_THREADS="$threads" LVICALIB_CALIBRATE_ARGS="$calibrate_args"
# One job per noise draw; a refused draw is an outcome (its row says so).
# The settings go by the environment: GNU parallel joins a command's words
# into one line, so an empty argument would vanish and shift the rest.
export LVICALIB_MC_SCENARIO="$scenario" LVICALIB_MC_RIG="$rig" LVICALIB_MC_DURATION="$duration" \
  LVICALIB_MC_ESTIMATION="$estimation"
seq 1 "$n" | parallel --jobs "$jobs" --joblog "$out/joblog.tsv" --halt never \
  bash tools/consistency_job.sh {} "$out" || true
{
  /usr/bin/python3 tools/consistency_row.py --header
  for s in $(seq 1 "$n"); do cat "$out/$s/rows.csv" 2>/dev/null || true; done
} >"$out/runs.csv"
/usr/bin/python3 tools/consistency_summary.py "$out/runs.csv" "${check[@]}" | tee "$out/summary.txt"
exit "${PIPESTATUS[0]}"
