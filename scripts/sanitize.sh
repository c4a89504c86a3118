#!/usr/bin/env bash
# Issue #21: builds the library and the whole test suite with GCC's AddressSanitizer +
# UndefinedBehaviorSanitizer (float-cast-overflow included, every report fatal) in
# ./build-asan and runs every CTest test under them, the apps' command-line tests
# included. The benchmarks are left out (the suite does not run them), and so is
# install_and_consume, since an outside project linking an instrumented library would
# need the sanitizer flags itself (the normal build runs it). -O1: the sanitizers' own
# advice, and a build about half as long as RelWithDebInfo's -O2 -g.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${PCL_MCHMM_ASAN_BUILD_DIR:-$ROOT/build-asan}"
export PCL_MCHMM_DATA_DIR="${PCL_MCHMM_DATA_DIR:-$ROOT/../shared/data}"
start=$(date +%s)
cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DPCL_MCHMM_SANITIZE=ON -DPCL_MCHMM_BUILD_APPS=ON -DPCL_MCHMM_BUILD_BENCHMARKS=OFF \
  -DPCL_MCHMM_WITH_OPEN3D=OFF "$@" # Open3D is a comparison only, not our code to instrument
# SANITIZE_TARGETS: build only these targets (default: everything); SANITIZE_TESTS: a
# CTest -R regex (default: every test); SANITIZE_EXCLUDE: a CTest -E regex of tests to
# leave out besides install_and_consume (default: none).
# shellcheck disable=SC2086
cmake --build "$BUILD_DIR" -j"$(nproc)" ${SANITIZE_TARGETS:+--target $SANITIZE_TARGETS}
built=$(date +%s)
# Leak checking stays on; VTK's and PCL's static singletons are not our leaks, so the
# suppressions name them.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/scripts/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
cd "$BUILD_DIR"
status=0
ctest --output-on-failure -j"$(nproc)" --timeout 1200 \
  -E "^install_and_consume\$${SANITIZE_EXCLUDE:+|$SANITIZE_EXCLUDE}" \
  ${SANITIZE_TESTS:+-R "$SANITIZE_TESTS"} || status=$?
echo "[pcl_mchmm] sanitizer build $((built - start)) s, tests $(($(date +%s) - built)) s" >&2
exit $status
