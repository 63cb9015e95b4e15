#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang, ASan and UBSan, and runs
# each for a time, two at a time (one a core).
# Usage: tools/fuzz.sh [seconds per target (default 60)] [target ...]
#   Seeds: tools/fuzz_seeds.py (from the tests' data), then the corpus each
#   run grows, kept in build-fuzz/corpus/<target>/ across runs. A crash,
#   leak, timeout (10 s an input) or out-of-memory (2 GB) leaves its input in
#   build-fuzz/artifacts/ and fails the script; make it a regression test.
#   The executions of each target are printed at the end.
# Environment:
#   LVICALIB_FUZZ_RUNS=N            stop each target after N executions instead
#                                   of after the seconds (the seconds then cap it)
#   LVICALIB_FUZZ_MALLOC_CONTEXT=K  frames ASan records per allocation (its
#                                   default 30). ASan keeps every distinct
#                                   allocation stack for the process's life, and
#                                   the YAML parsers' recursion makes new ones
#                                   on most inputs: target_yaml_fuzzer grew by
#                                   1.3 KB an input at 30 frames and reached the
#                                   2 GB limit near a million inputs, flat at
#                                   510 MB with 1 frame. Long runs set 1 or 2; a
#                                   finding is replayed at full depth with
#                                   build-fuzz/fuzz/<target> <artifact>.
#   LVICALIB_FUZZ_LEDGER=FILE       append one CSV row per target to FILE (date,
#                                   target, commit, executions, exec/s, peak RSS
#                                   in MB, result), as docs/fuzz_ledger.csv holds
#                                   the long runs; the commit gets "+changes"
#                                   when src/ or fuzz/ differ from it
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
if ! [[ "$seconds" =~ ^[0-9]+$ ]]; then
  echo "tools/fuzz.sh: the first argument is the seconds per target, got '$seconds'" >&2
  exit 2
fi
bash tools/install_deps.sh
BUILD_DIR="${LVICALIB_FUZZ_BUILD_DIR:-build-fuzz}"
CC=clang CXX=clang++ cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DLVICALIB_FUZZ=ON -DBUILD_TESTING=OFF > "$BUILD_DIR.configure.log" 2>&1 ||
  { cat "$BUILD_DIR.configure.log" >&2; exit 1; }
cmake --build "$BUILD_DIR" -j"$(nproc)" --target lvicalib_fuzzers
all=(bag_fuzzer rosbag2_fuzzer ros2_message_fuzzer mcap_fuzzer mcap_chunk_fuzzer folder_fuzzer pointcloud_fuzzer image_fuzzer png_fuzzer pcd_fuzzer camchain_yaml_fuzzer
     imu_yaml_fuzzer target_yaml_fuzzer rig_yaml_fuzzer ground_truth_yaml_fuzzer truth_trajectory_fuzzer)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${all[@]}")
/usr/bin/python3 tools/fuzz_seeds.py "$BUILD_DIR/seeds"
mkdir -p "$BUILD_DIR/artifacts" "$BUILD_DIR/logs"
malloc_context="${LVICALIB_FUZZ_MALLOC_CONTEXT:-30}"
runs="${LVICALIB_FUZZ_RUNS:--1}"
if ! [[ "$malloc_context" =~ ^[0-9]+$ ]] || ! [[ "$runs" =~ ^-?[0-9]+$ ]]; then
  echo "tools/fuzz.sh: LVICALIB_FUZZ_MALLOC_CONTEXT and LVICALIB_FUZZ_RUNS must be integers," \
    "got '$malloc_context' and '$runs'" >&2
  exit 2
fi
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=0:malloc_context_size=$malloc_context"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
run_one() {
  local t="$1"
  mkdir -p "$BUILD_DIR/corpus/$t"
  "$BUILD_DIR/fuzz/$t" "$BUILD_DIR/corpus/$t" "$BUILD_DIR/seeds/$t" \
    -max_total_time="$seconds" -runs="$runs" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 \
    -artifact_prefix="$BUILD_DIR/artifacts/$t-" > "$BUILD_DIR/logs/$t.log" 2>&1
}
export -f run_one
export BUILD_DIR seconds runs
ledger="${LVICALIB_FUZZ_LEDGER:-}"
commit=""
if [ -n "$ledger" ]; then
  commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
  [ -n "$(git status --porcelain -- src fuzz 2>/dev/null)" ] && commit="$commit+changes"
  [ -s "$ledger" ] || echo "date,target,commit,executions,exec_per_s,peak_rss_mb,result" > "$ledger"
fi
failed=0
printf '%s\n' "${targets[@]}" | xargs -P "$(nproc)" -I{} bash -c 'run_one {}' || failed=1
printf '%-26s %12s %10s  %s\n' target executions exec/s result
for t in "${targets[@]}"; do
  log="$BUILD_DIR/logs/$t.log"
  executed=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | awk '{print $2}' | tail -1)
  rate=$(grep -o 'exec/s: [0-9]*' "$log" | awk '{print $2}' | tail -1)
  result=ok
  if grep -q -E 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|SUMMARY: ' "$log"; then
    result="FAILED: $(grep -m1 -E 'ERROR:|runtime error:' "$log") (log: $log)"
    failed=1
  fi
  printf '%-26s %12s %10s  %s\n' "$t" "${executed:-?}" "${rate:-?}" "$result"
  if [ -n "$ledger" ]; then
    average=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | awk '{print $2}' | tail -1)
    peak=$(grep -o 'stat::peak_rss_mb: *[0-9]*' "$log" | awk '{print $2}' | tail -1)
    printf '%s,%s,%s,%s,%s,%s,"%s"\n' "$(date -u +%F)" "$t" "$commit" "${executed:-}" "${average:-}" \
      "${peak:-}" "${result//\"/\"\"}" >> "$ledger"
  fi
done
exit "$failed"
