#!/usr/bin/env bash
# The two learning comparisons of the paper (section 7.3) as benchmarks, plots and tables:
#   - Fig. 10: accuracy on a non-IID stream vs the number of classes, SRF / ORF / HT
#     (BM_ForestNonIidClasses in bench/ForestBench.cpp, synthetic data)  -> docs/forest_non_iid.png
#   - Table III: the forest with VOP / box colour difference / colour probe / depth probe features,
#     ScanNet scene0000_00 -> scene0000_01 (BM_FeatureComparison in
#     bench/FeatureComparisonBench.cpp)                                   -> docs/feature_comparison.png
# and prints both tables as markdown on stdout (benchmark output goes to a log).
#
# Usage: python_free_scripts/plots.sh [--no-build] [--replot]
#   --no-build  use the vdbpaint_bench already in $BUILD_DIR/bin (no package check, no build)
#   --replot    do not run the benchmarks: re-plot the CSV files of the last run
# Environment: VDBPAINT_BUILD_DIR, VDBPAINT_JOBS (see common.sh); VDBPAINT_PLOTS_DIR (CSV, data
# files and log; default $BUILD_DIR/plots); VDBPAINT_FEATURE_EPOCHS (training epochs of the feature
# comparison, default 60).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

BUILD=1
RUN=1
for arg in "$@"; do
  case "$arg" in
    --no-build) BUILD=0 ;;
    --replot) RUN=0; BUILD=0 ;;
    -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "plots.sh: unknown argument '$arg' (try --help)" >&2; exit 2 ;;
  esac
done

if [ "$BUILD" -eq 1 ]; then
  install_missing_packages
  build_release
fi
command -v gnuplot >/dev/null || { echo "plots.sh: gnuplot is not installed (apt-get install gnuplot-nox)" >&2; exit 1; }

BENCH="$BUILD_DIR/bin/vdbpaint_bench"
OUT="${VDBPAINT_PLOTS_DIR:-$BUILD_DIR/plots}"
DOCS="$ROOT/docs"
mkdir -p "$OUT" "$DOCS"
NONIID_CSV="$OUT/forest_non_iid.csv"
FEATURE_CSV="$OUT/feature_comparison.csv"
LOG="$OUT/bench.log"

if [ "$RUN" -eq 1 ]; then
  [ -x "$BENCH" ] || { echo "plots.sh: $BENCH not found (build first, or set VDBPAINT_BUILD_DIR)" >&2; exit 1; }
  : >"$LOG"
  echo "running BM_ForestNonIidClasses (a few seconds); log: $LOG" >&2
  "$BENCH" --benchmark_filter='^BM_ForestNonIidClasses/' \
    --benchmark_out="$NONIID_CSV" --benchmark_out_format=csv >>"$LOG" 2>&1
  echo "running BM_FeatureComparison (about 1-2 minutes on 2 cores)" >&2
  "$BENCH" --benchmark_filter='^BM_FeatureComparison/' \
    --benchmark_out="$FEATURE_CSV" --benchmark_out_format=csv >>"$LOG" 2>&1
fi
for f in "$NONIID_CSV" "$FEATURE_CSV"; do
  [ -s "$f" ] || { echo "plots.sh: $f is missing or empty (run without --replot)" >&2; exit 1; }
done

# extract CSV FIELD...: prints, per benchmark row of the Google Benchmark CSV file, the second
# component of the benchmark name (the argument or capture name, "classes:" stripped), then the
# named columns, tab-separated. Rows of skipped benchmarks print "SKIPPED<tab>message" instead.
extract() {
  local csv="$1"
  shift
  awk -v fields="$*" '
    function csvsplit(line, f,    n, i, c, q, cur) {
      n = 0; cur = ""; q = 0
      for (i = 1; i <= length(line); i++) {
        c = substr(line, i, 1)
        if (c == "\"") { q = !q; continue }
        if (c == "," && !q) { f[++n] = cur; cur = ""; continue }
        cur = cur c
      }
      f[++n] = cur
      return n
    }
    BEGIN { nf = split(fields, want, " ") }
    !header && /^name,/ {
      n = csvsplit($0, h)
      for (i = 1; i <= n; i++) col[h[i]] = i
      for (i = 1; i <= nf; i++) if (!(want[i] in col)) { print "no column " want[i] > "/dev/stderr"; exit 1 }
      header = 1
      next
    }
    header {
      csvsplit($0, f)
      split(f[col["name"]], parts, "/")
      key = parts[2]
      sub(/^classes:/, "", key)
      if (f[col["error_occurred"]] == "true") { print "SKIPPED\t" f[col["error_message"]]; next }
      line = key
      for (i = 1; i <= nf; i++) line = line "\t" f[col[want[i]]]
      print line
    }
  ' "$csv"
}

NONIID_DAT="$OUT/forest_non_iid.dat"
FEATURE_DAT="$OUT/feature_comparison.dat"
{
  printf '# classes\tsrf\torf\tht\tsrf_iid\n'
  extract "$NONIID_CSV" accuracy_srf accuracy_orf accuracy_ht accuracy_srf_iid
} >"$NONIID_DAT"
{
  printf '# feature\taccuracy\tclass_average\tmean_iou\ttrain_s\tpredict_voxels_per_s\tepochs\n'
  extract "$FEATURE_CSV" accuracy class_average mean_iou train_s predict_voxels_per_s epochs
} >"$FEATURE_DAT"

if grep -q '^SKIPPED' "$NONIID_DAT"; then
  echo "plots.sh: BM_ForestNonIidClasses was skipped: $(grep -m1 '^SKIPPED' "$NONIID_DAT" | cut -f2)" >&2
  exit 1
fi

gnuplot <<EOF
set terminal pngcairo size 800,520 font "sans,11" noenhanced
set output "$DOCS/forest_non_iid.png"
set title "Non-IID stream (class k after all of classes < k), synthetic 509-d features, 8 trees"
set xlabel "number of classes"
set ylabel "held-out accuracy"
set yrange [0:1.05]
set xtics 2
set grid
set key bottom left
plot "$NONIID_DAT" using 1:2 with linespoints lw 2 pt 7 title "SRF (streaming forest, reservoirs)", \
     "" using 1:3 with linespoints lw 2 pt 5 title "ORF (online random forest)", \
     "" using 1:4 with linespoints lw 2 pt 9 title "HT (Hoeffding forest)", \
     "" using 1:5 with linespoints lw 1 dt 2 pt 6 lc rgb "gray40" title "SRF, same samples in IID order"
EOF

FEATURES_OK=1
if grep -q '^SKIPPED' "$FEATURE_DAT"; then
  FEATURES_OK=0
  echo "plots.sh: BM_FeatureComparison was skipped: $(grep -m1 '^SKIPPED' "$FEATURE_DAT" | cut -f2)" >&2
else
  gnuplot <<EOF
set terminal pngcairo size 800,520 font "sans,11" noenhanced
set output "$DOCS/feature_comparison.png"
set title "Features (Table III): train ScanNet scene0000_00, test scene0000_01, 8 trees"
set ylabel "score on scene0000_01 ground truth"
set yrange [0:1]
set grid ytics
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.85 border -1
set boxwidth 0.95
set key top right
plot "$FEATURE_DAT" using 2:xtic(1) title "overall accuracy" lc rgb "#1f77b4", \
     "" using 3 title "class average accuracy" lc rgb "#ff7f0e", \
     "" using 4 title "mean IoU" lc rgb "#2ca02c", \
     "" using (\$0-0.25):(\$2+0.02):(sprintf("%.3f", \$2)) with labels font ",9" notitle, \
     "" using (\$0):(\$3+0.02):(sprintf("%.3f", \$3)) with labels font ",9" notitle, \
     "" using (\$0+0.25):(\$4+0.02):(sprintf("%.3f", \$4)) with labels font ",9" notitle
EOF
fi

# Markdown tables (percentages with one decimal).
echo "### Table III: features (ScanNet scene0000_00 -> scene0000_01)"
echo
if [ "$FEATURES_OK" -eq 1 ]; then
  echo "| feature | overall accuracy | class average | mean IoU | train s | predict voxels/s |"
  echo "|---|---:|---:|---:|---:|---:|"
  awk -F'\t' '!/^#/ { printf "| %s | %.1f %% | %.1f %% | %.1f %% | %.1f | %.0f k |\n", $1, 100*$2, 100*$3, 100*$4, $5, $6/1000; e = $7 }
              END { if (e) printf "\n(%d training epochs of 1000 voxels per class)\n", e }' "$FEATURE_DAT"
else
  echo "(skipped: $(grep -m1 '^SKIPPED' "$FEATURE_DAT" | cut -f2))"
fi
echo
echo "### Fig. 10: held-out accuracy on a non-IID stream (synthetic)"
echo
echo "| classes | SRF | ORF | HT | SRF, IID order |"
echo "|---:|---:|---:|---:|---:|"
awk -F'\t' '!/^#/ { printf "| %s | %.1f %% | %.1f %% | %.1f %% | %.1f %% |\n", $1, 100*$2, 100*$3, 100*$4, 100*$5 }' "$NONIID_DAT"
echo
echo "plots: $DOCS/forest_non_iid.png $( [ "$FEATURES_OK" -eq 1 ] && echo "$DOCS/feature_comparison.png"); data: $OUT" >&2
