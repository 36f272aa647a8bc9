#!/usr/bin/env bash
# The main job: set up, build, then render the built-in sample scene into an RGB-D sequence,
# fuse it, and export a Houdini/Blender VDB and a PLY mesh. Outputs go to out/ (or $1).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_missing_packages
build_release
OUT="${1:-$ROOT/out}"
mkdir -p "$OUT"
VDBPAINT="$BUILD_DIR/bin/vdbpaint"
"$VDBPAINT" sample -o "$OUT/sample-seq"
"$VDBPAINT" fuse "$OUT/sample-seq" --voxel 0.01 -o "$OUT/sample-scene.vdb"
"$VDBPAINT" export "$OUT/sample-scene.vdb" --vdb "$OUT/sample-dcc.vdb" --mesh "$OUT/sample-mesh.ply"
"$VDBPAINT" info "$OUT/sample-dcc.vdb"
echo
echo "outputs:"
echo "  sequence     $OUT/sample-seq/ (colour, depth, pose, ground-truth labels)"
echo "  scene        $OUT/sample-scene.vdb (sdf, weight, color)"
echo "  DCC volume   $OUT/sample-dcc.vdb (surface, density, color, label) for Houdini/Blender"
echo "  mesh         $OUT/sample-mesh.ply (binary PLY, per-vertex colour)"
