#!/usr/bin/env bash
# The batch issue's figures on the shared data set: the five scannet-rooms scans and
# scene0000_00/01 in one manifest, labelled with a forest trained on the five rooms painted as
# forest-figures.sh paints them (simulated 5 cm dabs, seed 1, default training). Prints:
#   local      the first run (seconds, scans per hour) and a rerun that skips every scan
#   kill       kill -9 during a run (after KILL_AFTER scans are done), a rerun: every scan done,
#              label grids equal to the local run's, no temporary file left
#   slurm      the manifest through a one-node Slurm cluster (as root; tests/slurm/one-node-cluster.sh),
#              two tasks at once: label grids equal to the local run's
#   overhead   scene0001_00 by the bare commands (import, predict, export) against batch --row 0,
#              REPEATS pairs, one after the other: the median of each and of their ratio
# Runs are compared by summary.tsv (label checksums, band voxels, histograms) and byte by byte:
# each scan's labels.vdb, dcc.vdb and mesh.ply, the VDB files but for the 36-byte file UUID that
# OpenVDB writes into every header. Inputs, the forest and the
# runs are kept in WORK; the local run is reused by later stages when it is there.
#
# Usage: python_free_scripts/batch-figures.sh [--no-build] [WORK] [STAGE...]
#   STAGE  local, kill, slurm, overhead (default all, in that order)
#   WORK   default $BUILD_DIR/batch-figures
# Environment: VDBPAINT_DATA (default ../shared/data beside the repository), VDBPAINT_BUILD_DIR,
# REPEATS (default 3), KILL_AFTER (default 3).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

BUILD=1
WORK=""
STAGES=()
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) BUILD=0 ;;
    -h|--help) sed -n '2,20p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    local|kill|slurm|overhead) STAGES+=("$1") ;;
    -*) echo "batch-figures.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
    *) WORK="$1" ;;
  esac
  shift
done
[ ${#STAGES[@]} -gt 0 ] || STAGES=(local kill slurm overhead)
require_scannet_data batch-figures.sh
DATA="${VDBPAINT_DATA:-$ROOT/../shared/data}"
WORK="$(realpath -m "${WORK:-$BUILD_DIR/batch-figures}")"
if [ "$BUILD" -eq 1 ]; then
  install_missing_packages "${CLI_PACKAGES[@]}"
  build_cli
fi
V="$BUILD_DIR/bin/vdbpaint"
ROOMS=(scene0001_00 scene0002_00 scene0003_00 scene0004_00 scene0005_00)
mkdir -p "$WORK"
cd "$WORK"

fail() { echo "batch-figures.sh: $*" >&2; exit 1; }
# seconds COMMAND...: runs it quietly, prints its wall time in seconds.
seconds() {
  local start end
  start=$(date +%s.%N)
  "$@" >>"$WORK/commands.log" 2>&1 || fail "failed: $* (see $WORK/commands.log)"
  end=$(date +%s.%N)
  echo "$start $end" | awk '{ printf "%.2f", $2 - $1 }'
}
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
# labels SUMMARY: id, status, band voxels, label checksum and histogram per scan.
labels() { cut -f1,2,4,6,7 "$1"; }
# same_outputs DIR_A DIR_B: every scan's outputs equal, byte by byte (VDB files but for the UUID at bytes 22-57).
same_outputs() {
  local id file
  for id in $(tail -n +2 dataset.tsv | cut -f1); do
    for file in labels.vdb dcc.vdb mesh.ply; do
      [ "$(stat -c %s "$1/$id/$file")" = "$(stat -c %s "$2/$id/$file")" ] || return 1
      [ "$(cmp -l "$1/$id/$file" "$2/$id/$file" | awk '$1 > 57' | wc -l)" -eq 0 ] || return 1
    done
  done
}
batch() { "$V" batch dataset.tsv --model rooms.forest --threads 2 "$@"; }

prepare() {
  local s classes="$DATA/scannet-rooms/nyu40-classes.txt"
  for s in "${ROOMS[@]}"; do
    [ -s "$s.vdb" ] || "$V" import "$DATA/scannet-rooms/$s.labels.ply" --classes "$classes" -o "$s.vdb" >>commands.log 2>&1
    [ -s "$s.strokes" ] || "$V" simulate-strokes "$s.vdb" --per-points 200 --radius 0.05 --seed 1 -o "$s.strokes" >>commands.log 2>&1
    [ -s "$s-labelled.vdb" ] || "$V" label "$s.vdb" --strokes "$s.strokes" -o "$s-labelled.vdb" >>commands.log 2>&1
  done
  [ -s rooms.forest ] || "$V" train "${ROOMS[@]/%/-labelled.vdb}" --seed 1 -o rooms.forest >>commands.log 2>&1
  {
    printf 'id\tinput\tclasses\n'
    for s in "${ROOMS[@]}"; do printf '%s\t%s\t%s\n' "$s" "$DATA/scannet-rooms/$s.labels.ply" "$classes"; done
    for s in scene0000_00 scene0000_01; do
      printf '%s\t%s\t%s\n' "$s" "$DATA/scannet-scene0000/$s.labels.ply" "$DATA/scannet-scene0000/nyu40-classes.txt"
    done
  } >dataset.tsv
}

stage_local() {
  rm -rf local
  local first again
  first=$(seconds batch -o local)
  again=$(seconds batch -o local)
  tail -n 1 commands.log | grep -q "7 done (0 labelled now)" || fail "the rerun labelled a scan again"
  printf 'local\t7 scans in %s s (%s scans/h); rerun skipping all: %s s (%s s per scan)\n' "$first" \
    "$(awk -v s="$first" 'BEGIN { printf "%.0f", 7 * 3600 / s }')" "$again" "$(awk -v s="$again" 'BEGIN { printf "%.2f", s / 7 }')"
}

stage_kill() {
  rm -rf killed
  batch -o killed >killed.log 2>&1 &
  local pid=$! done_now
  until [ "$(find killed -name done.tsv 2>/dev/null | wc -l)" -ge "${KILL_AFTER:-3}" ]; do
    kill -0 "$pid" 2>/dev/null || fail "the run ended before the kill"
    sleep 0.2
  done
  sleep 2 # into the next scan's work
  kill -9 "$pid"
  wait "$pid" 2>/dev/null || true
  done_now=$(find killed -name done.tsv | wc -l)
  local rerun
  rerun=$(seconds batch -o killed)
  local temporaries
  temporaries=$(find killed -name '*.tmp-*' | wc -l)
  diff <(labels local/summary.tsv) <(labels killed/summary.tsv) >/dev/null || fail "after the kill: labels differ from the local run"
  same_outputs local killed || fail "after the kill: outputs differ from the local run's"
  printf 'kill\tkilled with %s of 7 done; rerun %s s: 7 done, outputs equal to the local run, %s temporaries left\n' \
    "$done_now" "$rerun" "$temporaries"
}

stage_slurm() {
  [ "$(id -u)" -eq 0 ] || { echo "slurm	skipped: the one-node cluster needs root"; return 0; }
  source "$ROOT/tests/slurm/one-node-cluster.sh"
  local cluster
  cluster="$(mktemp -d /tmp/vdbpaint-slurm.XXXXXX)"
  trap 'cluster_stop "$cluster"' EXIT
  cluster_start "$cluster" 2 60 || fail "the Slurm cluster did not start (logs in $cluster)"
  rm -rf slurm
  local start end
  start=$(date +%s.%N)
  "$V" batch dataset.tsv --model rooms.forest -o slurm --slurm --max-running 2 >>commands.log 2>&1 || fail "sbatch failed"
  cluster_wait_idle 3600 || fail "the jobs did not end"
  end=$(date +%s.%N)
  cluster_stop "$cluster"
  trap - EXIT
  diff <(labels local/summary.tsv) <(labels slurm/summary.tsv) >/dev/null || fail "Slurm labels differ from the local run (slurm/summary.tsv)"
  same_outputs local slurm || fail "the Slurm outputs differ from the local run's"
  printf 'slurm\t7 tasks, 2 at once, one CPU each: %s s; outputs equal to the local run\n' \
    "$(echo "$start $end" | awk '{ printf "%.1f", $2 - $1 }')"
}

stage_overhead() {
  local scan="$DATA/scannet-rooms/scene0001_00.labels.ply" classes="$DATA/scannet-rooms/nyu40-classes.txt"
  local i bare row ratios=() bares=() rows=()
  for i in $(seq "${REPEATS:-3}"); do
    rm -rf bare row && mkdir bare
    bare=$(seconds bash -c "'$V' import '$scan' --classes '$classes' -o bare/i.vdb --threads 2 &&
      '$V' predict bare/i.vdb --model rooms.forest -o bare/labels.vdb &&
      '$V' export bare/labels.vdb --vdb bare/dcc.vdb --mesh bare/mesh.ply")
    row=$(seconds batch -o row --row 0)
    bares+=("$bare") rows+=("$row") ratios+=("$(awk -v a="$row" -v b="$bare" 'BEGIN { print a / b }')")
  done
  printf 'overhead\tscene0001_00, %s pairs: bare %s s (%s), batch --row %s s (%s); batch/bare median %.3f (%s)\n' "${REPEATS:-3}" \
    "$(printf '%s\n' "${bares[@]}" | median)" "${bares[*]}" "$(printf '%s\n' "${rows[@]}" | median)" "${rows[*]}" \
    "$(printf '%s\n' "${ratios[@]}" | median)" "${ratios[*]}"
}

prepare
for stage in "${STAGES[@]}"; do
  [ "$stage" = local ] || [ -f local/summary.tsv ] || stage_local
  "stage_$stage"
done
