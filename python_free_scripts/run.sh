#!/usr/bin/env bash
# The main job: the whole of SemanticPaint on the built-in synthetic room, with the project's own
# commands. Renders an RGB-D sequence, fuses it with its ground-truth label images, paints a
# simulated user's dabs, propagates them, trains the forest, labels a second rendering of the room
# from other viewpoints, and exports the labelled volume, mesh and images.
#
#   python_free_scripts/run.sh [OUT] [--viewer]
#
# OUT defaults to out/. --viewer also builds vdbpaint-viewer and opens the labelled room in it.
# Each step's messages go to OUT/logs/<step>.log; a failing step prints its log and stops.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

OUT="$ROOT/out"
VIEWER=0
for arg in "$@"; do
  case "$arg" in
    --viewer) VIEWER=1 ;;
    -h|--help) sed -n '2,10s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; exit 0 ;;
    -*) echo "run.sh: unknown option '$arg' (see --help)" >&2; exit 2 ;;
    *) OUT="$arg" ;;
  esac
done

start=$SECONDS
packages=("${CLI_PACKAGES[@]}")
[ "$VIEWER" -eq 1 ] && packages+=("${VIEWER_PACKAGES[@]}")
install_missing_packages "${packages[@]}"
echo "packages ready in $((SECONDS - start)) s"
built=$SECONDS
echo "building the CLI$([ "$VIEWER" -eq 1 ] && echo " and the viewer") (Release, $BUILD_DIR) ..."
build_cli $([ "$VIEWER" -eq 1 ] && echo viewer)
echo "built in $((SECONDS - built)) s"

"$ROOT/python_free_scripts/main-job.sh" "$BUILD_DIR/bin/vdbpaint" "$OUT"
echo "run.sh: $((SECONDS - start)) s in all"

if [ "$VIEWER" -eq 1 ]; then
  [ -n "${DISPLAY:-}" ] || { echo "no display (DISPLAY is unset): open $OUT/room-labelled.vdb in $BUILD_DIR/bin/vdbpaint-viewer on a desktop" >&2; exit 1; }
  exec "$BUILD_DIR/bin/vdbpaint-viewer" "$OUT/room-labelled.vdb"
fi
echo "next: python_free_scripts/run.sh $OUT --viewer   (builds vdbpaint-viewer and opens the labelled room in it)"
