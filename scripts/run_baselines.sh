#!/usr/bin/env bash
# Regenerates the "Baselines" results of docs/experiments.md: every descriptor (MC-HMM, geodesic spin images, exponential
# map descriptor, PCL SHOT / FPFH / spin images / RoPS) through mchmm_eval_tosca on the same keypoints, in six runs:
#   tosca, noise                 TOSCA (4 classes) and the david0 noise experiment, every descriptor at d_K (the
#                                paper's protocol);
#   tosca_smoothed, noise_smoothed  the same with the baselines (all but FPFH) given the same Taubin-smoothed meshes
#                                as MC-HMM's default (--baseline-smoothing), since a user of those descriptors could
#                                smooth too;
#   tosca_tuned, noise_tuned     every descriptor at its own best support radius (TUNED, chosen on clean TOSCA by
#                                scripts/run_radius_scan.sh), the noise run also on the smoothed copies: the
#                                baselines as their best users would run them.
#   tosca_tuned_csls             tosca_tuned with every descriptor's costs ranked after CSLS hubness reduction
#                                (--csls $CSLS): another ranking protocol, applied alike to all of them.
# Writes results/baselines/<run>/ (RESULT_<name>.json, RESULTS.md, one PNG per class / noise level), validates every
# JSON against docs/tosca_result.schema.json, copies the figures to docs/baselines/ and rewrites the block between the
# "baselines:begin/end" markers of docs/experiments.md. About 45 minutes on 2 cores (FPFH at d_K takes a third).
#   PCL_MCHMM_BUILD_DIR  build directory with mchmm_eval_tosca (default ./build; built if missing)
#   THREADS              OpenMP threads (default: nproc)
#   RUNS                 which runs to (re)do (default all six; the report needs all on disk)
# `--report-only` skips the runs and only validates, copies the figures and rewrites the block.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
# The smoothing length given to the baselines: 'same' = MC-HMM's own in the same run (MCHMMSettings::smoothing_scale).
SMOOTHING="${SMOOTHING:-same}"
# Each descriptor's best support radius in units of d_K on clean TOSCA (docs/results.md, radius_scan block; MC-HMM's
# is d_K itself).
TUNED="${TUNED:-gsi:0.75,emd:0.6,shot:0.6,fpfh:0.25,spin:0.25,rops:0.35}"
# Neighbourhood size of the CSLS run (mchmm_eval_tosca --csls).
CSLS="${CSLS:-5}"
OUT="$ROOT/results/baselines"
APP="$BUILD_DIR/apps/mchmm_eval_tosca"
if [ ! -x "$APP" ]; then
  cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
  cmake --build "$BUILD_DIR" --target mchmm_eval_tosca -j"$THREADS"
fi
mkdir -p "$OUT"
# RUNS: which of the four runs to (re)do (default all; the report needs all four on disk).
RUNS="${RUNS:-tosca noise noise_smoothed tosca_smoothed tosca_tuned noise_tuned tosca_tuned_csls}"
run() { [[ " $RUNS " == *" $1 "* ]]; }
if [ "${1:-}" != "--report-only" ]; then
  if run tosca; then
    "$APP" --descriptor all --out-dir "$OUT/tosca" --threads "$THREADS" 2>&1 | tee "$OUT/tosca.log"
  fi
  if run noise; then
    "$APP" --descriptor all --out-dir "$OUT/noise" --noise 0.25,0.5,0.75,1.0 --threads "$THREADS" 2>&1 |
      tee "$OUT/noise.log"
  fi
  # The same with the baselines on MC-HMM's smoothed copies (FPFH left out: 1.3 s per keypoint, and weakest).
  if run noise_smoothed; then
    "$APP" --descriptor mchmm,gsi,emd,shot,rops,spin --out-dir "$OUT/noise_smoothed" --noise 0.25,0.5,0.75,1.0 \
      --baseline-smoothing "$SMOOTHING" --threads "$THREADS" 2>&1 | tee "$OUT/noise_smoothed.log"
  fi
  if run tosca_smoothed; then
    "$APP" --descriptor mchmm,gsi,emd,shot,rops,spin --out-dir "$OUT/tosca_smoothed" \
      --baseline-smoothing "$SMOOTHING" --threads "$THREADS" 2>&1 | tee "$OUT/tosca_smoothed.log"
  fi
  if run tosca_tuned; then
    "$APP" --descriptor all --out-dir "$OUT/tosca_tuned" --radius-scale "$TUNED" --threads "$THREADS" 2>&1 |
      tee "$OUT/tosca_tuned.log"
  fi
  if run noise_tuned; then
    "$APP" --descriptor all --out-dir "$OUT/noise_tuned" --noise 0.25,0.5,0.75,1.0 --radius-scale "$TUNED" \
      --baseline-smoothing "$SMOOTHING" --threads "$THREADS" 2>&1 | tee "$OUT/noise_tuned.log"
  fi
  if run tosca_tuned_csls; then
    "$APP" --descriptor all --out-dir "$OUT/tosca_tuned_csls" --radius-scale "$TUNED" --csls "$CSLS" \
      --threads "$THREADS" 2>&1 | tee "$OUT/tosca_tuned_csls.log"
  fi
fi
python3 "$ROOT/scripts/validate_results.py" "$OUT"/tosca/RESULT_*.json "$OUT"/noise/RESULT_*.json \
  "$OUT"/noise_smoothed/RESULT_*.json "$OUT"/tosca_smoothed/RESULT_*.json "$OUT"/tosca_tuned/RESULT_*.json \
  "$OUT"/noise_tuned/RESULT_*.json "$OUT"/tosca_tuned_csls/RESULT_*.json
mkdir -p "$ROOT/docs/baselines"
cp "$OUT"/tosca/*.png "$OUT"/noise/*.png "$ROOT/docs/baselines/"
python3 - "$OUT" "$TUNED" "$CSLS" > "$OUT/BLOCK.md" <<'PY'
import pathlib, sys
out = pathlib.Path(sys.argv[1])
read = lambda run: (out / run / "RESULTS.md").read_text()
figs = lambda run: " ".join(f"![{p.stem}](baselines/{p.name})" for p in sorted((out / run).glob("*.png")))
print(f"""## Baselines: TOSCA, full resolution (`bash scripts/run_baselines.sh`)

Same keypoints (the MC-HMM saliency keypoints of each pose 0), same support radius d_K (5% of pose 0's
bounding-box diagonal, for every pose), same ranking code; "describe ms/keypoint" is wall time over every
described keypoint (reference + 3 test poses), measured in the same run. Cells: P@1 / P@5 / P@15.

{read("tosca")}
{figs("tosca")}

## Baselines: david0 + Gaussian vertex noise (sigma in TOSCA units). Cells: P@1 / P@15.

{read("noise")}
{figs("noise")}

## Baselines given MC-HMM's smoothed copies (`--baseline-smoothing 6`)

MC-HMM's default describes a Taubin-smoothed copy of each mesh (smoothing length 6 ring spacings); a user of
the other descriptors could smooth too, so here they describe the same copies (FPFH left out: slowest and
weakest). TOSCA, cells P@1 / P@5 / P@15:

{read("tosca_smoothed")}
david0 + noise, cells P@1 / P@15:

{read("noise_smoothed")}
## Every descriptor at its own best support radius (`--radius-scale $TUNED`)

Each baseline at the support radius that gave it the best mean P@1 on clean TOSCA (docs/results.md, "radius
scan"; MC-HMM stays at d_K, its best); the keypoints stay the same. TOSCA, cells P@1 / P@5 / P@15:

{read("tosca_tuned")}
david0 + noise, the baselines also on MC-HMM's smoothed copies, at the radii tuned on clean data (a radius chosen
on clean data is not the best under noise: at d_K on the same copies SHOT and RoPS do better, above), cells P@1 /
P@15:

{read("noise_tuned")}
## The same, ranked after CSLS hubness reduction (`--radius-scale $TUNED --csls $CSLS`)

Another ranking protocol, applied alike to every descriptor: each cost c(i, j) becomes 2 c(i, j) minus the mean of
reference i's $CSLS smallest costs minus the mean of test keypoint j's $CSLS smallest, so that a test keypoint close to
many references (a hub) no longer takes the first place of all of them. TOSCA, cells P@1 / P@5 / P@15:

{read("tosca_tuned_csls")}""".replace("$TUNED", sys.argv[2]).replace("$CSLS", sys.argv[3]))
PY
python3 "$ROOT/scripts/update_doc_block.py" "$ROOT/docs/experiments.md" baselines "$OUT/BLOCK.md" \
  scripts/run_baselines.sh
