#!/usr/bin/env bash
# Set up, build, run the Google Benchmark suite and print a table of medians.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_missing_packages
build_release
"$BUILD_DIR/bin/vdbpaint_bench" --benchmark_format=console "$@" | grep -E "Benchmark|----|_median|_mean" 
