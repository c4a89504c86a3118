#!/usr/bin/env bash
# Acceptance run of issue #6: registers the 10 Stanford bunny scans with MC-HMM, FPFH and SHOT (same keypoints,
# assignment, RANSAC and view graph) and PCL's SampleConsensusPrerejective, with ICP, in one run.
# Usage: scripts/register_bunny.sh BUILD_DIR OUT_DIR [extra mchmm_register options]
set -euo pipefail
BUILD=${1:?build dir}
OUT=${2:?output dir}
shift 2
DATA=${PCL_MCHMM_DATA_DIR:-$(dirname "$0")/../../shared/data}/stanford/bunny
VIEWS=""
for v in bun000 bun045 bun090 bun180 bun270 bun315 chin ear_back top2 top3; do VIEWS="$VIEWS $DATA/$v.ply"; done
RUN=()
if command -v xvfb-run >/dev/null; then RUN=(xvfb-run -a -s "-screen 0 1280x1024x24"); fi
# shellcheck disable=SC2086
"${RUN[@]}" "$BUILD/apps/mchmm_register" $VIEWS --conf "$DATA/bun.conf" -o "$OUT" --threads 2 --grid-stride 2 \
  --icp --descriptor mchmm,fpfh,shot --baseline prerejective --screenshot registered.png "$@" 2>&1 | grep -v range_grid
