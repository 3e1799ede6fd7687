#!/usr/bin/env bash
# What `make demo` runs until the closed loop lands: the default scene (an overhand knot
# in nylon rope, seed 0) simulated, described, perceived and analysed, stage by stage.
set -euo pipefail
cd "$(dirname "$0")/.."
TANGLED=${TANGLED:-build/apps/tangled/tangled}
OUT=${OUT:-out/demo}
mkdir -p "$OUT"
echo "== tangled $($TANGLED --version): demo into $OUT"
echo "-- 1. simulate the default scene (MuJoCo rope, Kinect-like camera)"
$TANGLED simulate --knot loose-overhand --rope nylon --seed 0 --out "$OUT/scene"
echo "-- 2. the cloud the camera saw"
$TANGLED cloud-info "$OUT/scene/cloud.pcd"
echo "-- 3. perceive it: table, segments, ordering, crossings, knot"
$TANGLED infer "$OUT/scene" --svg "$OUT/inferred.svg"
echo "-- 4. the ground truth's knot structure, for comparison"
$TANGLED knot --gauss "$(sed -n 's/.*"gauss_code": *"\([^"]*\)".*/\1/p' "$OUT/scene/truth.json" | head -1)"
echo "== wrote $OUT/scene (cloud, depth, rgb, truth, scene.svg) and $OUT/inferred.svg"
