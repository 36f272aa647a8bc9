#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ (clang, ASan + UBSan) in build-fuzz/ and runs each (or those
# named) on its corpus for SECONDS (default 60), one after the other; prints per target the inputs it ran and
# any finding (crash, sanitizer report, leak, timeout, out-of-memory), exits 1 after a finding.
#   fuzz.sh [SECONDS] [TARGET...]      e.g. fuzz.sh 20 FuzzPlyFile FuzzSceneLoad
# VDBPAINT_FUZZ_RUNS=N runs N inputs per target instead of SECONDS (FuzzSceneLoad N/4 unless
# named); VDBPAINT_FUZZ_SEED (default 1) seeds libFuzzer's mutations; VDBPAINT_FUZZ_BUILD_DIR
# (default build-fuzz/). The working corpora grow in BUILD_DIR/corpus/<target>/, seeded from
# fuzz/corpus/, samples/, the library's writers (vdbpaint-fuzz-seeds) and small cuts of
# ../shared/data when it is there; findings go to BUILD_DIR/findings/.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
BUILD_DIR="${VDBPAINT_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
SECONDS_PER_TARGET="${1:-60}"
shift || true

# Debian's clang 14; libFuzzer and the sanitizer runtimes are in libclang-rt-14-dev.
install_missing_packages "${CLI_PACKAGES[@]}" clang libclang-rt-14-dev
configure -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
  -DVDBPAINT_FUZZ=ON -DVDBPAINT_BUILD_TESTS=OFF -DVDBPAINT_BUILD_BENCH=OFF -DVDBPAINT_BUILD_VIEWER=OFF
cmake --build "$BUILD_DIR" -j "$JOBS" --target vdbpaint_fuzz >>"$BUILD_DIR.log" 2>&1 || build_failed

TARGETS=("$@")
ALL_TARGETS=0
if [ ${#TARGETS[@]} -eq 0 ]; then
  ALL_TARGETS=1
  for source in "$ROOT"/fuzz/Fuzz*.cpp; do TARGETS+=("$(basename "$source" .cpp)"); done
fi

# seed_corpora: the working corpora, from every seed source (existing entries are kept).
seed_corpora() {
  local corpus="$BUILD_DIR/corpus" data="${VDBPAINT_DATA:-$ROOT/../shared/data}"
  for t in "${TARGETS[@]}"; do
    mkdir -p "$corpus/$t"
    [ -d "$ROOT/fuzz/corpus/$t" ] && cp "$ROOT/fuzz/corpus/$t"/* "$corpus/$t/"
  done
  "$BUILD_DIR/fuzz/vdbpaint-fuzz-seeds" "$corpus" >/dev/null
  mkdir -p "$corpus"/{FuzzClassTable,FuzzEventScript,FuzzSceneJson,FuzzSevenScenes,FuzzRedwoodReader,FuzzPlyFile}
  cp "$ROOT/samples/classes.txt" "$corpus/FuzzClassTable/"
  cp "$ROOT/samples/viewer-demo.events" "$corpus/FuzzEventScript/"
  cp "$ROOT/samples/room.json" "$corpus/FuzzSceneJson/"
  [ -d "$data" ] || return 0
  # Real files, cut to a few KB (never copied into the repository: see ../shared/data/README.md).
  local kitchen="$data/7scenes-redkitchen" icl="$data/icl-livingroom1/trajectory.log" scannet="$data/scannet-rooms/scene0001_00.labels.ply"
  [ -f "$kitchen/frame-000000.pose.txt" ] &&
    { cat "$kitchen/frame-000000.pose.txt"; echo "----"; cat "$kitchen/camera-intrinsics.txt"; } >"$corpus/FuzzSevenScenes/redkitchen.txt"
  [ -f "$icl" ] && head -n 15 "$icl" >"$corpus/FuzzRedwoodReader/icl-livingroom1.log"
  [ -f "$data/formats/trajectory.log" ] && cp "$data/formats/trajectory.log" "$corpus/FuzzRedwoodReader/open3d.log"
  if [ -f "$scannet" ]; then
    # The header with a vertex count of 40, then 40 vertices of 19 bytes (x y z float, rgb, label, instance).
    local header
    header=$(grep -m 1 -abo end_header "$scannet" | cut -d: -f1)
    { head -c $((header + 11)) "$scannet" | sed 's/^element vertex .*/element vertex 40/'
      dd if="$scannet" bs=1 skip=$((header + 11)) count=$((40 * 19)) status=none; } >"$corpus/FuzzPlyFile/scannet-cut.ply"
  fi
}

# executed LOG: the inputs libFuzzer reports having run, summed over the processes of LOG.
executed() { sed -n 's/^stat::number_of_executed_units: *//p' "$1" | awk '{ n += $1 } END { print n + 0 }'; }

seed_corpora
mkdir -p "$BUILD_DIR/findings" "$BUILD_DIR/logs"
# total_runs TARGET: the inputs it runs, none (a time limit) without VDBPAINT_FUZZ_RUNS. With no
# targets named (CI's run), FuzzSceneLoad runs a quarter of the count: each of its inputs is a VDB
# file of about 100 KB that OpenVDB reads in full (tens of inputs a second, against thousands for
# the text parsers; docs/performance.md#fuzzing). Named, it runs the full count.
total_runs() {
  if [ -z "${VDBPAINT_FUZZ_RUNS:-}" ]; then echo ""
  elif [ "$1" = FuzzSceneLoad ] && [ "$ALL_TARGETS" = 1 ]; then echo $((VDBPAINT_FUZZ_RUNS / 4))
  else echo "$VDBPAINT_FUZZ_RUNS"; fi
}
# leaks_on_damaged_input TARGET: whether the library under it leaks on bad input (FuzzSceneLoad:
# OpenVDB 10 keeps the partly read tree of a damaged VDB file).
leaks_on_damaged_input() { [ "$1" = FuzzSceneLoad ]; }
# chunk_runs TARGET: the most inputs one process runs (0: no limit). OpenVDB 10 leaks the partly
# read tree of a damaged VDB file, about 250 KB an input, which passed the 2 GB limit after 6 000
# to 11 000 inputs; so FuzzSceneLoad runs in processes of 2 500, each going on from the corpus the
# last one left, with the next seed (its count includes each process's run of that corpus).
chunk_runs() { if leaks_on_damaged_input "$1"; then echo 2500; else echo 0; fi; }
# The targets write each input to a file for the parsers that take a path: in memory (tmpfs) they
# run about three times as many inputs.
[ -w /dev/shm ] && export TMPDIR=/dev/shm
export LSAN_OPTIONS="suppressions=$ROOT/tests/lsan.supp"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$ROOT/fuzz/ubsan.supp"
# leak_check TARGET: 0 for FuzzSceneLoad: OpenVDB 10 leaks the partly read tree of a damaged VDB
# file (tests/lsan.supp names it, but its frames, without frame pointers, cannot be matched here).
leak_check() { if leaks_on_damaged_input "$1"; then echo 0; else echo 1; fi; }
# fuzz_target TARGET LOG: runs TARGET to its limit, one process after another of at most
# chunk_runs inputs; returns the exit status of the first process that found something.
fuzz_target() {
  local t=$1 log=$2 wanted chunk begin ran=0 process=0 n
  wanted=$(total_runs "$t") chunk=$(chunk_runs "$t") begin=$(date +%s)
  : >"$log"
  while :; do
    local args=()
    if [ -n "$wanted" ]; then
      n=$((wanted - ran)); [ "$chunk" -gt 0 ] && [ $n -gt "$chunk" ] && n=$chunk
      [ $n -gt 0 ] || break
      args=(-runs=$n)
    else
      n=$((SECONDS_PER_TARGET - ($(date +%s) - begin)))
      [ $n -gt 0 ] || break
      args=(-max_total_time=$n); [ "$chunk" -gt 0 ] && args+=(-runs="$chunk")
    fi
    ASAN_OPTIONS="detect_leaks=$(leak_check "$t")" nice -n "${VDBPAINT_FUZZ_NICE:-10}" "$BUILD_DIR/fuzz/$t" "${args[@]}" \
      -seed=$((${VDBPAINT_FUZZ_SEED:-1} + process)) -detect_leaks="$(leak_check "$t")" -rss_limit_mb=2048 -timeout=10 \
      -print_final_stats=1 -artifact_prefix="$BUILD_DIR/findings/$t-" "$BUILD_DIR/corpus/$t" </dev/null >>"$log" 2>&1 || return $?
    ran=$(executed "$log") process=$((process + 1))
    [ "$chunk" -gt 0 ] || break
  done
}
findings=0
for t in "${TARGETS[@]}"; do
  log="$BUILD_DIR/logs/$t.log"
  start=$(date +%s)
  set +e
  fuzz_target "$t" "$log"
  rc=$?
  set -e
  runs=$(executed "$log")
  line="$t: ${runs:-?} inputs in $(($(date +%s) - start)) s, corpus $(find "$BUILD_DIR/corpus/$t" -type f | wc -l) files"
  if [ $rc -eq 0 ]; then
    echo "$line, no finding"
  else
    findings=$((findings + 1))
    artifact=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -n 1)
    echo "$line, FINDING: $(grep -m 1 -E "ERROR|runtime error|==[0-9]+==|uncaught|deadly|timeout|out-of-memory" "$log")"
    echo "  input: ${artifact:-none written}; log: $log"
  fi
done
[ $findings -eq 0 ] || { echo "$findings of ${#TARGETS[@]} targets found a problem" >&2; exit 1; }
