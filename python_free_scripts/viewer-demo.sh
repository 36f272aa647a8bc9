#!/usr/bin/env bash
# The viewer's scripted demo: imports ScanNet scene0000_00 (../shared/data), replays
# samples/viewer-demo.events under Xvfb (strokes, then annotate, train and predict modes, then
# the provenance view) and writes a screenshot of each to
# docs/viewer_{annotate,train,predict,provenance}.png. Prints the frame rate while painting and
# the stroke-to-propagation latency the viewer measured.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_missing_packages
build_release "$@"
DATA="$ROOT/../shared/data/scannet-scene0000"
[ -d "$DATA" ] || { echo "viewer-demo: $DATA not found (it needs the shared ScanNet scan)" >&2; exit 1; }
DEMO="$BUILD_DIR/viewer-demo"
mkdir -p "$DEMO"
if [ ! -f "$DEMO/scene0000_00.vdb" ]; then
  "$BUILD_DIR/bin/vdbpaint" import "$DATA/scene0000_00.labels.ply" --classes "$DATA/nyu40-classes.txt" -o "$DEMO/scene0000_00.vdb"
fi
xvfb-run -a -s "-screen 0 1280x1024x24" "$BUILD_DIR/bin/vdbpaint-viewer" "$DEMO/scene0000_00.vdb" \
  --events "$ROOT/samples/viewer-demo.events" --save "$DEMO/scene0000_00.labelled.vdb"
echo "screenshots: $ROOT/docs/viewer_annotate.png viewer_train.png viewer_predict.png viewer_provenance.png"
