#!/usr/bin/env bash
# ThreadSanitizer run with an instrumented oneTBB. Debian's libtbb is not built with TSan, so
# TSan cannot see a TBB loop hand its workers' writes back to the caller and reports a false race
# at every join. This script builds Debian's own source package of the installed oneTBB
# (apt-get source, signature-checked through a private deb-src list; same version and patches as
# libtbb-dev) with TBB_SANITIZE=thread, builds vdbpaint with -DVDBPAINT_TSAN=ON against the
# system headers, and runs the tests with the instrumented libtbb.so.12 first on the library
# path. A TSan report fails its test.
#
# Usage: python_free_scripts/tsan.sh
# Environment: VDBPAINT_BUILD_DIR (default build-tsan), VDBPAINT_TEST_REGEX (default: the
# threaded parts), VDBPAINT_JOBS. The instrumented oneTBB is kept in BUILD_DIR/tbb-tsan.
: "${VDBPAINT_BUILD_DIR:=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/build-tsan}"
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
THREADED='TsdfIntegrator|SequenceFusion|LabelImageFusion|MeanField|BackgroundTrainer|PaintSession|SurfaceView|SurfaceSplat|SurfacePoints|FrameTracker|ViewerScript|TemporaryFile'
TBB_TSAN="$BUILD_DIR/tbb-tsan"

# fetch_tbb_source DIR: Debian's source package of the installed libtbb-dev, unpacked in DIR/src.
fetch_tbb_source() {
  local dir="$1" version apt
  version=$(dpkg-query -W -f='${source:Version}' libtbb-dev)
  mkdir -p "$dir/parts" "$dir/lists/partial" "$dir/cache"
  local suite
  for suite in bookworm bookworm-updates; do
    printf 'Types: deb-src\nURIs: http://deb.debian.org/debian\nSuites: %s\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n\n' "$suite"
  done >"$dir/parts/debian.sources"
  printf 'Types: deb-src\nURIs: http://deb.debian.org/debian-security\nSuites: bookworm-security\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
    >>"$dir/parts/debian.sources"
  apt=(-o Dir::Etc::SourceList=/dev/null -o "Dir::Etc::SourceParts=$dir/parts" -o "Dir::State::Lists=$dir/lists"
       -o "Dir::Cache=$dir/cache")
  apt-get "${apt[@]}" update -qq >/dev/null
  (cd "$dir" && apt-get "${apt[@]}" source -qq --download-only "onetbb=$version" >/dev/null 2>&1)
  rm -rf "$dir/src"
  # apt-get checked the files against the Sources index Debian's archive key signs; the uploader's
  # own signature on the .dsc needs debian-keyring, which is not needed for that.
  dpkg-source --no-check -x "$dir"/onetbb_*.dsc "$dir/src" >/dev/null
}

# build_tbb_tsan: libtbb with TBB_SANITIZE=thread in TBB_TSAN/lib (made once).
build_tbb_tsan() {
  [ -e "$TBB_TSAN/lib/libtbb.so.12" ] && return 0
  echo "building Debian's oneTBB $(dpkg-query -W -f='${Version}' libtbb-dev) with ThreadSanitizer in $TBB_TSAN"
  install_missing_packages dpkg-dev
  local work="$BUILD_DIR/tbb-tsan-src"
  fetch_tbb_source "$work"
  cmake -S "$work/src" -B "$work/build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTBB_SANITIZE=thread -DTBB_TEST=OFF \
    -DTBB_STRICT=OFF -DTBB4PY_BUILD=OFF -DCMAKE_INSTALL_PREFIX="$TBB_TSAN" >"$work.log" 2>&1
  cmake --build "$work/build" -j "$JOBS" >>"$work.log" 2>&1
  cmake --install "$work/build" >>"$work.log" 2>&1
}

install_missing_packages
mkdir -p "$BUILD_DIR"
build_tbb_tsan
build_release -DVDBPAINT_TSAN=ON -DVDBPAINT_BUILD_BENCH=OFF
cd "$BUILD_DIR"
set +e
# The tests and the commands they start load the instrumented libtbb.so.12 (same soname as
# Debian's); Mesa's llvmpipe renders on the calling thread, as its own threads synchronise in
# uninstrumented code.
LD_LIBRARY_PATH="$TBB_TSAN/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" LP_NUM_THREADS=0 \
  ctest --output-on-failure -j "$JOBS" -R "${VDBPAINT_TEST_REGEX:-$THREADED}" >ctest.log 2>&1
rc=$?
set -e
grep -E "\*\*\*Failed|\(Failed\)|\*\*\*Timeout|\*\*\*Exception" ctest.log | head -40 || true
grep -E "^[0-9]+% tests passed" ctest.log
exit $rc
