#!/usr/bin/env bash
# The main job's pipeline, with a built vdbpaint (run.sh builds it first, the tests run it too):
#
#   python_free_scripts/main-job.sh VDBPAINT OUT
#
# Renders the built-in room into an RGB-D sequence, fuses it with its ground-truth label images,
# simulates a user's dabs, propagates them, trains the forest, labels a second rendering of the
# room from other viewpoints, and exports the labelled volume, mesh and images into OUT. Prints a
# line per step, both accuracies and the outputs. Each step's messages go to OUT/logs/<step>.log;
# a failing step prints its log and stops (exit 1).
set -euo pipefail
[ $# -eq 2 ] || { sed -n '2,10s/^# \{0,1\}//p' "${BASH_SOURCE[0]}" >&2; exit 2; }
VDBPAINT="$1"
OUT="$2"
mkdir -p "$OUT/logs"
OUT="$(cd "$OUT" && pwd)"
START=$SECONDS
STEP=0
STEPS=12

# step NAME DESCRIPTION COMMAND...: runs the command with its output in OUT/logs/NAME.log.
step() {
  local name="$1" what="$2"
  shift 2
  STEP=$((STEP + 1))
  local t0=$SECONDS
  printf '[%2d/%d] %-60s' "$STEP" "$STEPS" "$what"
  if ! "$@" >"$OUT/logs/$name.log" 2>&1; then
    echo " FAILED"
    cat "$OUT/logs/$name.log" >&2
    exit 1
  fi
  echo " $((SECONDS - t0)) s"
}

# Renders a labelled scene from the first camera of a sequence (sample's 320x240 Kinect-like
# camera): render_views SCENE SEQ PREFIX writes PREFIX-color.png and PREFIX-labels.png.
render_views() {
  "$VDBPAINT" render "$1" --pose "$2/frame-000000.pose.txt" --intrinsics 292.5,292.5,160,120 --size 320x240 \
    -o "$3-color.png" --labels "$3-labels.png"
}
render_both() {
  render_views "$OUT/room-labelled.vdb" "$OUT/room-seq" "$OUT/room" &&
    render_views "$OUT/room2-predicted.vdb" "$OUT/room2-seq" "$OUT/room2"
}

step sample "render the room (60 RGB-D frames with label images)" \
  "$VDBPAINT" sample -o "$OUT/room-seq"
step fuse "fuse it at 2 cm, with its ground-truth labels" \
  "$VDBPAINT" fuse "$OUT/room-seq" --labels --voxel 0.02 -o "$OUT/room.vdb"
step dabs "simulate a user: a 5 cm dab per 200 voxels of each object" \
  "$VDBPAINT" simulate-strokes "$OUT/room.vdb" --per-points 200 --radius 0.05 --seed 1 -o "$OUT/user.strokes"
step label "propagate the dabs (mean-field)" \
  "$VDBPAINT" label "$OUT/room.vdb" --strokes "$OUT/user.strokes" -o "$OUT/room-labelled.vdb"
step eval-label "score the propagation against the ground truth" \
  "$VDBPAINT" eval "$OUT/room-labelled.vdb"
step train "train the forest on the labelled room" \
  "$VDBPAINT" train "$OUT/room-labelled.vdb" --seed 1 --per-class 100 --context-blocks 1 -o "$OUT/room.forest"
step sample2 "render the room again from a lower, nearer orbit" \
  "$VDBPAINT" sample -o "$OUT/room2-seq" --seed 2 --orbit-radius-scale 0.7 --orbit-height-offset -0.4 --orbit-phase 45
step fuse2 "fuse the second rendering, with its ground truth" \
  "$VDBPAINT" fuse "$OUT/room2-seq" --labels --voxel 0.02 -o "$OUT/room2.vdb"
step predict "label the second rendering with the forest and mean-field" \
  "$VDBPAINT" predict "$OUT/room2.vdb" --model "$OUT/room.forest" -o "$OUT/room2-predicted.vdb"
step eval-predict "score the prediction against the ground truth" \
  "$VDBPAINT" eval "$OUT/room2-predicted.vdb"
step export "export it: a DCC VDB and a PLY mesh coloured by class" \
  "$VDBPAINT" export "$OUT/room-labelled.vdb" --vdb "$OUT/room-labelled-dcc.vdb" --mesh "$OUT/room-labelled-mesh.ply" --mesh-color label
step render "render the labels of both rooms, beside their colours" render_both

score() { sed -n 's/^label vs gt_label: \(overall [0-9.]*, class-average [0-9.]*, mean IoU [0-9.]*\).*/\1/p' "$1"; }
echo
echo "accuracy of the propagated dabs (room):        $(score "$OUT/logs/eval-label.log")"
echo "accuracy of the forest (second rendering):     $(score "$OUT/logs/eval-predict.log")"
echo
echo "outputs in $OUT:"
echo "  room-labelled-dcc.vdb   for Houdini/Blender: surface, density, color, label and prob_<class> grids"
echo "  room-labelled-mesh.ply  triangle mesh coloured by class, with a per-vertex label"
echo "  room-labels.png         the propagated labels seen from the first camera, beside room-color.png
  room2-labels.png        the forest's labels of the second rendering, beside room2-color.png"
echo "  room-labelled.vdb       the labelled scene (open it in vdbpaint-viewer to paint more)"
echo "  room2-predicted.vdb     the second rendering, labelled by the forest"
echo "  room.forest             the trained forest (vdbpaint predict --model)"
echo "  user.strokes            the simulated user's dabs (vdbpaint label --strokes)"
echo "  room-seq/, room2-seq/   the rendered RGB-D sequences; logs/: each step's messages"
echo "pipeline: $((SECONDS - START)) s"
