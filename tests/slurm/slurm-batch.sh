#!/usr/bin/env bash
# `vdbpaint batch --slurm` on a real single-node Slurm cluster started here: munged, slurmctld
# and slurmd on localhost (one-node-cluster.sh). Three small scans, one of them a truncated PLY: two
# done and one failed with its error; the damaged one fixed, --resubmit-failed runs only it; the
# label grids equal those of a local run. The daemons are stopped on every exit.
#
# Usage: slurm-batch.sh VDBPAINT   (ctest runs it; Debian's slurm-wlm and munge, which test.sh
# installs). Without them it skips with one line (exit 77), and fails under CI=true.
set -euo pipefail

V="$(realpath "$1")"
for tool in munged slurmctld slurmd sbatch squeue sinfo; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    [ "${CI:-}" = "true" ] && { echo "FAIL: CI=true but $tool (Debian slurm-wlm, munge) is missing"; exit 1; }
    echo "SKIP: $tool not found (apt-get install slurm-wlm munge)"
    exit 77
  fi
done
# The daemons run as root here (SlurmUser=root); another user cannot start them.
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: the one-node Slurm cluster needs root to start munged, slurmctld and slurmd"
  exit 77
fi

source "$(dirname "${BASH_SOURCE[0]}")/one-node-cluster.sh"
T="$(mktemp -d /tmp/vdbpaint-slurm.XXXXXX)"
on_exit() {
  rc=$?
  cluster_stop "$T"
  if [ $rc -ne 0 ] && [ $rc -ne 77 ]; then
    echo "--- logs ($T) ---"
    tail -n 20 "$T"/*.log "$T"/out/logs/*.log 2>/dev/null || true
  fi
  rm -rf "$T"
  exit $rc
}
trap on_exit EXIT
fail() { echo "FAIL: $*"; exit 1; }
cluster_start "$T" 2 10 || fail "the cluster did not start"

# Three small scans and a tiny forest.
cd "$T"
run() { timeout 120 "$V" "$@" >>"$T/inputs.log" 2>&1 || fail "vdbpaint $*"; }
run sample -o seq --frames 8 --size 160x120
run fuse seq --labels --voxel 0.05 -o scene.vdb
run simulate-strokes scene.vdb --per-points 100 -o dabs.strokes
run label scene.vdb --strokes dabs.strokes -o labelled.vdb
run train labelled.vdb --trees 2 --epochs 4 --per-class 200 --seed 3 -o m.forest
run export scene.vdb --mesh scan.ply
head -c 20000 scan.ply >damaged.ply
printf 'id\tinput\tvoxel\nroom\tscene.vdb\t\nmesh\tscan.ply\t0.05\ndamaged\tdamaged.ply\t0.05\n' >scans.tsv
BATCH=(batch scans.tsv --model m.forest --export labels --iterations 50)

wait_for_jobs() { cluster_wait_idle 180 || fail "the jobs did not end"; }
status_of() { awk -F'\t' -v id="$1" '$1 == id { print $2 }' out/summary.tsv; }

timeout 60 "$V" "${BATCH[@]}" -o out --slurm --max-running 2 >submit.txt 2>&1 || fail "submit: $(cat submit.txt)"
grep -q "submitted job array" submit.txt || fail "no job array: $(cat submit.txt)"
grep -q -- "--array=0-2%2" out/slurm/array.sbatch || fail "array.sbatch: $(cat out/slurm/array.sbatch)"
wait_for_jobs
[ -f out/summary.tsv ] || fail "the gather job wrote no summary"
[ "$(status_of room)" = done ] && [ "$(status_of mesh)" = done ] || fail "summary: $(cat out/summary.tsv)"
[ "$(status_of damaged)" = failed ] || fail "the damaged scan: $(cat out/summary.tsv)"
grep -q "damaged.ply: truncated" out/summary.tsv || fail "no error for the damaged scan: $(cat out/summary.tsv)"
grep -q "damaged" out/logs/gather.log || fail "the gather job lists no failed row: $(cat out/logs/gather.log)"
room_record=$(stat -c %Y.%s out/room/done.tsv)

cp scan.ply damaged.ply
timeout 60 "$V" "${BATCH[@]}" -o out --slurm --resubmit-failed >resubmit.txt 2>&1 || fail "resubmit: $(cat resubmit.txt)"
grep -q -- "--array=2$" out/slurm/array.sbatch || fail "resubmitted more than the failed row: $(cat out/slurm/array.sbatch)"
wait_for_jobs
for id in room mesh damaged; do [ "$(status_of "$id")" = done ] || fail "after the resubmit: $(cat out/summary.tsv)"; done
[ "$(stat -c %Y.%s out/room/done.tsv)" = "$room_record" ] || fail "a done scan ran again"

# The same label grids as a local run (their checksums in the summaries).
timeout 120 "$V" "${BATCH[@]}" -o local >local.txt 2>&1 || fail "local batch: $(cat local.txt)"
diff <(cut -f1,2,4,6,7 out/summary.tsv) <(cut -f1,2,4,6,7 local/summary.tsv) || fail "the Slurm and local label grids differ"
echo "PASS: job array, gather, resubmit of the failed row, labels as the local run"
