#!/usr/bin/env bash
# Set up, build, run the whole test suite; prints ctest's summary line. Pass
# -DVDBPAINT_SANITIZE=ON (with VDBPAINT_BUILD_DIR=build-asan) to run under ASan + UBSan, or
# -DVDBPAINT_TSAN=ON (with VDBPAINT_BUILD_DIR=build-tsan) under ThreadSanitizer. VDBPAINT_TEST_REGEX
# runs only the tests whose names it matches (ctest -R). Under CI (CI=true), or with
# VDBPAINT_FUZZ_RUNS=N, each fuzz target then runs N inputs (CI: 10000) from its seeds (fuzz.sh):
# a fixed count and seed, so a CI finding is found again by the same command. CI does not build
# the benchmarks (no test runs them; bench.sh builds them), which keeps its run under 35 minutes.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_missing_packages
ci_args=()
[ "${CI:-}" = "true" ] && ci_args=(-DVDBPAINT_BUILD_BENCH=OFF)
build_release "${ci_args[@]}" "$@"
cd "$BUILD_DIR"
set +e
ctest --output-on-failure -j "$JOBS" ${VDBPAINT_TEST_REGEX:+-R "$VDBPAINT_TEST_REGEX"} > ctest.log 2>&1
rc=$?
set -e
# Failed tests (with their output above them in ctest.log), then ctest's summary line.
grep -E "\*\*\*Failed|\(Failed\)|\*\*\*Timeout|\*\*\*Exception" ctest.log | head -40 || true
grep -E "^[0-9]+% tests passed" ctest.log
[ $rc -eq 0 ] || exit $rc
fuzz_runs="${VDBPAINT_FUZZ_RUNS:-}"
[ -z "$fuzz_runs" ] && [ "${CI:-}" = "true" ] && fuzz_runs=10000
[ -z "$fuzz_runs" ] || VDBPAINT_FUZZ_RUNS="$fuzz_runs" "$ROOT/python_free_scripts/fuzz.sh" 0
