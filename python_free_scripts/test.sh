#!/usr/bin/env bash
# Set up, build, run the whole test suite; prints ctest's summary line. Pass
# -DVDBPAINT_SANITIZE=ON (with VDBPAINT_BUILD_DIR=build-asan) to run under ASan + UBSan.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_missing_packages
build_release "$@"
cd "$BUILD_DIR"
set +e
ctest --output-on-failure -j "$JOBS" > ctest.log 2>&1
rc=$?
set -e
# Failed tests (with their output above them in ctest.log), then ctest's summary line.
grep -E "\*\*\*Failed|\(Failed\)|\*\*\*Timeout|\*\*\*Exception" ctest.log | head -40 || true
grep -E "^[0-9]+% tests passed" ctest.log
exit $rc
