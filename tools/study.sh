#!/usr/bin/env bash
# The random-rig study: N rigs drawn by `lvicalib simulate --random-rig SEED`
# (seeds 1..N), each simulated and calibrated as an independent job through
# GNU parallel; one CSV row per rig (tools/study_row.py), then the summary
# (tools/study_summary.py).
# Usage: tools/study.sh N [OUT] [--jobs J] [--duration S]
#   OUT defaults to out/study; J to the number of cores; S to each rig's own
#   duration (30-90 s). Installs what it needs and builds first.
#   tools/study.sh --compare ...: the comparison study (tools/study_compare.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--compare" ]; then
  shift
  exec bash tools/study_compare.sh "$@"
fi
n="${1:?usage: tools/study.sh N [OUT] [--jobs J] [--duration S]}"
shift
out="out/study"
if [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; then
  out="$1"
  shift
fi
jobs="$(nproc)"
duration=""
while [ $# -gt 0 ]; do
  case "$1" in
    --jobs) jobs="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    *) echo "tools/study.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
case "$n" in ''|*[!0-9]*) echo "tools/study.sh: N should be a whole number, but is '$n'" >&2; exit 2 ;; esac
if [ -z "${LVICALIB_BIN:-}" ]; then
  bash tools/install_deps.sh
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build -j"$(nproc)" --target lvicalib
fi
mkdir -p "$out"
out="$(cd "$out" && pwd)"
# The cores shared among the jobs: each job's simulate and calibrate get
# their share (at least one thread). Two jobs of two OpenMP threads each on
# two cores doubled the study's wall time (the idle threads spin).
case "$jobs" in ''|*[!0-9]*|0) echo "tools/study.sh: --jobs should be a whole number above 0, but is '$jobs'" >&2; exit 2 ;; esac
threads=$(( $(nproc) / jobs ))
[ "$threads" -ge 1 ] || threads=1
export LVICALIB_STUDY_THREADS="$threads"
# Each job is one rig; GNU parallel runs them, keeps their logs, and does not
# stop at a failed job (a refusal is an outcome, not an error of the study).
seq 1 "$n" | parallel --jobs "$jobs" --joblog "$out/joblog.tsv" --halt never \
  bash tools/study_job.sh {} "$out" "$duration" || true
{
  /usr/bin/python3 tools/study_row.py --header
  for s in $(seq 1 "$n"); do cat "$out/$s/row.csv" 2>/dev/null || true; done
} >"$out/rigs.csv"
/usr/bin/python3 tools/study_summary.py "$out/rigs.csv" | tee "$out/summary.txt"
