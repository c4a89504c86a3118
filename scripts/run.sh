#!/usr/bin/env bash
# The README's main command: installs missing dependencies, builds, then runs the main job on the shared
# data: describes a TOSCA mesh (printing the geodesic rings of a few keypoints) and runs the TOSCA
# matching benchmark. Results go to ./results (override with PCL_MCHMM_RESULTS_DIR).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
RESULTS="${PCL_MCHMM_RESULTS_DIR:-$ROOT/results}"
"$ROOT/scripts/install_dependencies.sh"
"$ROOT/scripts/build.sh"
mkdir -p "$RESULTS"
echo "== mchmm_describe on TOSCA david0 (rings of the first 3 keypoints) =="
"$BUILD_DIR/apps/mchmm_describe" "$PCL_MCHMM_DATA_DIR/tosca/david0.off" -o "$RESULTS/david0_signatures.pcd" \
  --threads "$THREADS" --print-rings 3
echo "== mchmm_eval_tosca (the paper's TOSCA protocol, 4 classes) =="
"$BUILD_DIR/apps/mchmm_eval_tosca" --out "$RESULTS/tosca_mchmm.json" --plot "$RESULTS/tosca_mchmm.png" \
  --threads "$THREADS"
