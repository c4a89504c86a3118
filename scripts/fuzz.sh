#!/usr/bin/env bash
# Issue #21: builds the libFuzzer targets with clang (ASan + UBSan + coverage) in
# ./build-fuzz and runs each for SECONDS (default 60) from the seed and regression
# corpora. A crash leaves its reproducer in build-fuzz/findings/<target>/; add it to
# fuzz/regression/<target>/ with the fix. usage: scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${PCL_MCHMM_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
SECONDS_PER_TARGET="${1:-60}"
shift || true
TARGETS=("$@")
((${#TARGETS[@]})) || TARGETS=(off ply pcd obj conf signature scene_json)
cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DPCL_MCHMM_BUILD_FUZZERS=ON \
  -DPCL_MCHMM_BUILD_TESTS=OFF -DPCL_MCHMM_BUILD_APPS=OFF -DPCL_MCHMM_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$BUILD_DIR" -j"$(nproc)" --target "${TARGETS[@]/#/fuzz_}"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
for t in "${TARGETS[@]}"; do
  work="$BUILD_DIR/corpus/$t" findings="$BUILD_DIR/findings/$t"
  mkdir -p "$work" "$findings"
  cp -n "$ROOT/fuzz/corpus/$t/"* "$ROOT/fuzz/regression/$t/"* "$work/" 2>/dev/null || true
  echo "[pcl_mchmm] fuzz_$t for ${SECONDS_PER_TARGET} s" >&2
  # The signature seeds are 36 KB per keypoint; the others stay small.
  max_len=4096; [ "$t" = signature ] && max_len=80000
  if ! "$BUILD_DIR/fuzz/fuzz_$t" -max_total_time="$SECONDS_PER_TARGET" -max_len="$max_len" \
      -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$findings/" \
      "$work" 2>"$BUILD_DIR/fuzz_$t.log"; then
    echo "[pcl_mchmm] fuzz_$t FAILED: see $BUILD_DIR/fuzz_$t.log and $findings" >&2
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$BUILD_DIR/fuzz_$t.log" | sed "s/^/  fuzz_$t /" >&2 || true
done
exit $status
