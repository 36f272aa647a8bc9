#!/usr/bin/env bash
# Shared set-up for run.sh, test.sh and bench.sh: install missing Debian packages (quietly, and
# only when something is missing), then configure and build in Release.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${VDBPAINT_BUILD_DIR:-$ROOT/build}"
JOBS="${VDBPAINT_JOBS:-$(nproc)}"

# Everything the build, the tests and the benchmarks need, from Debian bookworm.
PACKAGES=(
  build-essential cmake pkg-config
  libopenvdb-dev libboost-iostreams-dev libtbb-dev libblosc-dev
  libeigen3-dev libopencv-dev libopenexr-dev libnanoflann-dev
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libbenchmark-dev
  libvtk9-dev libgl1-mesa-dri gnuplot-nox xvfb xauth
)

install_missing_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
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

build_release() {
  local log="$BUILD_DIR.log"
  mkdir -p "$BUILD_DIR"
  if ! { cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@" && cmake --build "$BUILD_DIR" -j "$JOBS"; } >"$log" 2>&1; then
    grep -E "error|Error" "$log" | head -40 >&2
    echo "build failed; full log: $log" >&2
    exit 1
  fi
  grep -E "warning:" "$log" | head -20 || true
}
