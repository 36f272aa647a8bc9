#!/usr/bin/env bash
# The forest issue's figures on the ScanNet scans of the shared data set (2 cm imports, simulated
# 5 cm dabs, one per 200 ground-truth voxels of each object, seeds 1 and 2):
#   same room      paint, label, train, predict the same volume: propagation, forest_label, final
#   other capture  the same forest predicts the room's rescan (_01), imported without strokes
#   new rooms      train on four painted scannet-rooms scans (seed 1), predict the fifth; train
#                  on all five and predict scene0000_00
# Prints one tab-separated line per run (overall accuracy over all ground-truth voxels) and the
# train line (seconds, ms per 5000 samples per tree). Imports and labelled volumes are kept in
# WORK and reused, so a rerun only trains and predicts.
#
# Usage: python_free_scripts/forest-figures.sh [--no-build] [WORK] [-- TRAIN OPTIONS...]
#   WORK  where the imported scans, strokes, labels and forests go (default $BUILD_DIR/forest-figures)
# Environment: VDBPAINT_DATA (default ../shared/data beside the repository), VDBPAINT_BUILD_DIR,
# VDBPAINT_SEEDS (default "1 2").
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

BUILD=1
WORK=""
TRAIN_OPTIONS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) BUILD=0 ;;
    --) shift; TRAIN_OPTIONS=("$@"); break ;;
    -h|--help) sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "forest-figures.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
    *) WORK="$1" ;;
  esac
  shift
done
require_scannet_data forest-figures.sh
WORK="${WORK:-$BUILD_DIR/forest-figures}"
if [ "$BUILD" -eq 1 ]; then
  install_missing_packages "${CLI_PACKAGES[@]}"
  build_cli
fi
V="$BUILD_DIR/bin/vdbpaint"
mkdir -p "$WORK"
read -r -a SEEDS <<<"${VDBPAINT_SEEDS:-1 2}"
ROOMS=(scene0001_00 scene0002_00 scene0003_00 scene0004_00 scene0005_00)

# set_of SCAN: the shared data folder that holds it.
set_of() { case "$1" in scene0000_*) echo scannet-scene0000 ;; *) echo scannet-rooms ;; esac; }

# imported SCAN: the scan's 2 cm import (made once).
imported() {
  local vdb="$WORK/$1.vdb" set
  set=$(set_of "$1")
  [ -s "$vdb" ] || "$V" import "$DATA/$set/$1.labels.ply" --classes "$DATA/$set/nyu40-classes.txt" -o "$vdb" >/dev/null
  echo "$vdb"
}

# painted SCAN SEED: the scan labelled from its simulated dabs (made once).
painted() {
  local out="$WORK/$1-$2-labelled.vdb" vdb
  vdb=$(imported "$1")
  if [ ! -s "$out" ]; then
    "$V" simulate-strokes "$vdb" --per-points 200 --radius 0.05 --seed "$2" -o "$WORK/$1-$2.strokes" >/dev/null
    "$V" label "$vdb" --strokes "$WORK/$1-$2.strokes" -o "$out" >/dev/null 2>&1
  fi
  echo "$out"
}

overall() { "$V" eval "$1" "${@:2}" | head -1 | sed 's/.*overall \([0-9.]*\),.*/\1/'; }

# train OUT VOLUMES...: trains and prints the timing part of train's last line.
train() {
  local out="$1"
  shift
  "$V" train "$@" -o "$out" "${TRAIN_OPTIONS[@]}" 2>/dev/null | tail -1 | grep -o 'in [0-9.]* s.*tree'
}

printf 'protocol\tscan\tseed\tpropagation\tforest_label\tfinal\trescan\ttrain\n'
for scan in scene0000_00 "${ROOMS[@]}"; do
  for seed in "${SEEDS[@]}"; do
    labelled=$(painted "$scan" "$seed")
    timing=$(train "$WORK/$scan-$seed.forest" "$labelled")
    "$V" predict "$labelled" --model "$WORK/$scan-$seed.forest" -o "$WORK/predicted.vdb" >/dev/null
    rescan="-"
    set=$(set_of "$scan")
    if [ -f "$DATA/$set/${scan%_00}_01.labels.ply" ]; then
      "$V" predict "$(imported "${scan%_00}_01")" --model "$WORK/$scan-$seed.forest" -o "$WORK/rescan.vdb" >/dev/null
      rescan=$(overall "$WORK/rescan.vdb")
    fi
    printf 'same room\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$scan" "$seed" "$(overall "$labelled")" \
      "$(overall "$WORK/predicted.vdb" --grid forest_label)" "$(overall "$WORK/predicted.vdb")" "$rescan" "$timing"
  done
done
for target in "${ROOMS[@]}" scene0000_00; do
  sources=()
  for room in "${ROOMS[@]}"; do [ "$room" = "$target" ] || sources+=("$(painted "$room" 1)"); done
  timing=$(train "$WORK/rooms.forest" "${sources[@]}")
  "$V" predict "$(imported "$target")" --model "$WORK/rooms.forest" -o "$WORK/new.vdb" >/dev/null
  printf 'new room\t%s\t1\t-\t%s\t%s\t-\t%s\n' "$target" "$(overall "$WORK/new.vdb" --grid forest_label)" "$(overall "$WORK/new.vdb")" "$timing"
done
