#!/usr/bin/env bash
# The comparison study (tools/study.sh --compare): rigs crossed with noise
# draws, modes (individual camera-IMU, individual LiDAR-IMU, their chain,
# joint) and estimators (filtered, smoothed). Each rig is one Monte-Carlo
# run of tools/consistency.sh (its N draws through GNU parallel); their rows
# are joined into OUT/runs.csv with a leading `rig` column, and
# `lvicalib study-report` draws OUT/study.html and OUT/study.pdf from it.
# Usage: tools/study.sh --compare N [OUT] [--rigs "NAME ..."] [--random-rigs R]
#                                   [--duration S] [--jobs J]
#   NAME: a scenario of configs/sim/ (default: paper_suite vlp16); R: also
#   random rigs 1..R drawn into paper_suite (default 5). OUT defaults to
#   out/compare; J to the number of cores. OUT/timing.txt holds each rig's
#   wall time. Installs what it needs and builds first unless LVICALIB_BIN
#   names the binary.
set -euo pipefail
cd "$(dirname "$0")/.."
usage='usage: tools/study.sh --compare N [OUT] [--rigs "NAME ..."] [--random-rigs R] [--duration S] [--jobs J]'
n="${1:?$usage}"
shift
out="out/compare"
if [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; then
  out="$1"
  shift
fi
rigs="paper_suite vlp16"
random=5
pass=()
while [ $# -gt 0 ]; do
  case "$1" in
    --rigs) rigs="$2"; shift 2 ;;
    --random-rigs) random="$2"; shift 2 ;;
    --duration|--jobs) pass+=("$1" "$2"); shift 2 ;;
    *) echo "tools/study.sh --compare: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
case "$n" in ''|*[!0-9]*|0) echo "tools/study.sh --compare: N should be a whole number above 0, but is '$n'" >&2; exit 2 ;; esac
case "$random" in ''|*[!0-9]*) echo "tools/study.sh --compare: --random-rigs should be a whole number, but is '$random'" >&2; exit 2 ;; esac
for r in $rigs; do
  case "$r" in *[!A-Za-z0-9_]*) echo "tools/study.sh --compare: a rig name is a scenario's base name, not '$r'" >&2; exit 2 ;; esac
  [ -f "configs/sim/$r.yaml" ] || { echo "tools/study.sh --compare: no scenario configs/sim/$r.yaml" >&2; exit 2; }
done
if [ -z "${LVICALIB_BIN:-}" ]; then
  bash tools/install_deps.sh
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build -j"$(nproc)" --target lvicalib
  export LVICALIB_BIN="$PWD/build/lvicalib"
fi
mkdir -p "$out"
out="$(cd "$out" && pwd)"
: >"$out/timing.txt"
names=()
t_all=$(date +%s)
run_rig() {  # NAME, then consistency.sh's arguments after N and OUT
  local name="$1"
  shift
  local t0
  t0=$(date +%s)
  echo "== $name ($n draws)"
  bash tools/consistency.sh "$n" "$out/$name" "$@" "${pass[@]}" >"$out/$name.log" 2>&1 ||
    echo "   $name: tools/consistency.sh failed, see $out/$name.log"
  echo "$name $(( $(date +%s) - t0 )) s" >>"$out/timing.txt"
  names+=("$name")
}
for r in $rigs; do run_rig "$r" --scenario "configs/sim/$r.yaml"; done
for r in $(seq 1 "$random"); do
  [ "$random" -gt 0 ] || break
  run_rig "random_$r" --scenario configs/sim/paper_suite.yaml --random-rig "$r"
done
echo "total $(( $(date +%s) - t_all )) s" >>"$out/timing.txt"
{
  printf 'rig,'
  /usr/bin/python3 tools/consistency_row.py --header
  for name in "${names[@]}"; do
    [ -f "$out/$name/runs.csv" ] && tail -n +2 "$out/$name/runs.csv" | sed "s/^/$name,/"
  done
} >"$out/runs.csv"
"$LVICALIB_BIN" study-report "$out/runs.csv" --out "$out"
cat "$out/timing.txt"
