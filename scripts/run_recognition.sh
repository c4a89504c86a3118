#!/usr/bin/env bash
# Acceptance run of issues #7 and #17: generates the 50 benchmark scenes (seed 1, the 5-model library, every
# model at a 275 mm bounding-box diagonal), runs MC-HMM recognition by fitting and PCL's SHOT + GC, RoPS + GC
# and FPFH + SampleConsensusPrerejective baselines on them in one process (mchmm_eval_recognition; ~1-1.5 h on
# 2 cores, most of it the baselines), then recognises the Chef in the real UWA scene rs1 with a screenshot.
# Usage: scripts/run_recognition.sh BUILD_DIR OUT_DIR [extra mchmm_eval_recognition options]
set -euo pipefail
BUILD=${1:?build dir}
OUT=${2:?output dir}
shift 2
DATA=${PCL_MCHMM_DATA_DIR:-$(dirname "$0")/../../shared/data}
MODELS=(armadillo bull dino homer parasaurolophus_6700)
mkdir -p "$OUT"
"$BUILD/apps/mchmm_make_scenes" --models "${MODELS[@]}" --count 50 --seed 1 -o "$OUT/scenes"
"$BUILD/apps/mchmm_eval_recognition" --scenes "$OUT/scenes" --models "${MODELS[@]}" \
  --out "$OUT/recognition.json" --cache "$OUT/model_cache" "$@"
RUN=()
if command -v xvfb-run >/dev/null; then RUN=(xvfb-run -a -s "-screen 0 1280x1024x24"); fi
"${RUN[@]}" "$BUILD/apps/mchmm_recognize" --models "$DATA/uwa/chef.pcd" --scene "$DATA/uwa/rs1.pcd" \
  --model-size 0 --support-radius 0.03 --triangulate-voxel 0.004 --cache "$OUT/model_cache" \
  -o "$OUT/chef_rs1.json" --screenshot "$OUT/chef_rs1.png"
