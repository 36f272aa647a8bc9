#!/usr/bin/env bash
# Set up, build, run the whole test suite; prints ctest's summary line. Pass
# -DVDBPAINT_SANITIZE=ON (with VDBPAINT_BUILD_DIR=build-asan) to run under ASan + UBSan, or
# -DVDBPAINT_TSAN=ON (with VDBPAINT_BUILD_DIR=build-tsan) under ThreadSanitizer. VDBPAINT_TEST_REGEX
# runs only the tests whose names it matches (ctest -R). Under CI (CI=true), or with
# VDBPAINT_FUZZ_SECONDS=N, each fuzz target then runs for N seconds (CI: 15) (fuzz.sh).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_missing_packages
build_release "$@"
cd "$BUILD_DIR"
set +e
ctest --output-on-failure -j "$JOBS" ${VDBPAINT_TEST_REGEX:+-R "$VDBPAINT_TEST_REGEX"} > ctest.log 2>&1
rc=$?
set -e
# Failed tests (with their output above them in ctest.log), then ctest's summary line.
grep -E "\*\*\*Failed|\(Failed\)|\*\*\*Timeout|\*\*\*Exception" ctest.log | head -40 || true
grep -E "^[0-9]+% tests passed" ctest.log
[ $rc -eq 0 ] || exit $rc
fuzz_seconds="${VDBPAINT_FUZZ_SECONDS:-}"
[ -z "$fuzz_seconds" ] && [ "${CI:-}" = "true" ] && fuzz_seconds=15
[ -z "$fuzz_seconds" ] || "$ROOT/python_free_scripts/fuzz.sh" "$fuzz_seconds"
