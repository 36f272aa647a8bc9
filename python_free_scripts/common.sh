#!/usr/bin/env bash
# Shared set-up for run.sh, test.sh and bench.sh: install missing Debian packages (quietly, and
# only when something is missing), then configure and build in Release.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${VDBPAINT_BUILD_DIR:-$ROOT/build}"
JOBS="${VDBPAINT_JOBS:-$(nproc)}"

# What each part needs, from Debian bookworm: the library and CLI; the viewer (and rendering
# tests under Xvfb); the tests (vdb_print: a second VDB reader; blender renders the DCC export;
# slurm-wlm and munge run batch --slurm on a one-node cluster), benchmarks and plots.
CLI_PACKAGES=(
  build-essential cmake pkg-config
  libopenvdb-dev libboost-iostreams-dev libtbb-dev libblosc-dev zlib1g-dev
  libeigen3-dev libopencv-dev libopencv-contrib-dev libopenexr-dev libnanoflann-dev
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
)
VIEWER_PACKAGES=(libvtk9-dev libgl1-mesa-dri xvfb xauth)
TEST_PACKAGES=(libgtest-dev libbenchmark-dev gnuplot-nox libopenvdb-tools blender slurm-wlm munge)

# install_missing_packages [PACKAGE...]: installs those not yet installed (default: all of the above).
install_missing_packages() {
  local wanted=("$@")
  [ ${#wanted[@]} -eq 0 ] && wanted=("${CLI_PACKAGES[@]}" "${VIEWER_PACKAGES[@]}" "${TEST_PACKAGES[@]}")
  local missing=()
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "installing missing packages: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq >/dev/null || true
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# configure ARGS...: configures BUILD_DIR in Release; the log goes to BUILD_DIR.log.
configure() {
  mkdir -p "$BUILD_DIR"
  cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@" >"$BUILD_DIR.log" 2>&1 || build_failed
}

build_failed() {
  grep -E "error|Error" "$BUILD_DIR.log" | head -40 >&2
  echo "build failed; full log: $BUILD_DIR.log" >&2
  exit 1
}

# build_release [CMAKE ARGS...]: everything: library, CLI, viewer, tests and benchmarks.
build_release() {
  configure -DVDBPAINT_BUILD_TESTS=ON -DVDBPAINT_BUILD_BENCH=ON -DVDBPAINT_BUILD_VIEWER=ON "$@"
  cmake --build "$BUILD_DIR" -j "$JOBS" >>"$BUILD_DIR.log" 2>&1 || build_failed
  grep -E "warning:" "$BUILD_DIR.log" | head -20 || true
}

# build_cli [viewer]: only the library and the CLI (and, with "viewer", vdbpaint-viewer): what
# the main job needs, without the tests and benchmarks.
build_cli() {
  local viewer=OFF targets=(vdbpaint_cli)
  if [ "${1:-}" = viewer ]; then
    viewer=ON
    targets+=(vdbpaint_viewer)
  fi
  configure -DVDBPAINT_BUILD_TESTS=OFF -DVDBPAINT_BUILD_BENCH=OFF -DVDBPAINT_BUILD_VIEWER=$viewer
  cmake --build "$BUILD_DIR" -j "$JOBS" --target "${targets[@]}" >>"$BUILD_DIR.log" 2>&1 || build_failed
}

# require_scannet_data SCRIPT: sets DATA to the shared data set (VDBPAINT_DATA, default
# ../shared/data beside the repository) or exits naming SCRIPT when its ScanNet scans are missing.
require_scannet_data() {
  DATA="${VDBPAINT_DATA:-$ROOT/../shared/data}"
  [ -d "$DATA/scannet-rooms" ] && [ -d "$DATA/scannet-scene0000" ] ||
    { echo "$1: no ScanNet scans under $DATA (set VDBPAINT_DATA)" >&2; exit 1; }
}
