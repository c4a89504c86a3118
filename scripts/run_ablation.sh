#!/usr/bin/env bash
# Regenerates the MC-HMM observation ablation (docs/results.md, "Descriptor v2"): mchmm_eval_tosca on the four
# TOSCA classes and on the david0 noise experiment for each named configuration below, one after the other in one
# process tree on the same machine state. Writes results/ablation/<name>/{tosca,noise}.json and
# results/ablation/ABLATION.md (mean P@1 / P@15 clean, mean P@1 / P@15 over the four noise levels, P@1 at
# sigma 0.5, the share of rank-1 misses that land on the mirror twin, describe ms per keypoint).
#   PCL_MCHMM_BUILD_DIR  build directory with mchmm_eval_tosca (default ./build)
#   THREADS              OpenMP threads (default: nproc)
#   ONLY                 space-separated configuration names to run (default: all); the table lists every
#                        configuration with results on disk
# Usage: bash scripts/run_ablation.sh [--report-only]
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
OUT="${ABLATION_OUT:-$ROOT/results/ablation}"
APP="$BUILD_DIR/apps/mchmm_eval_tosca"
NOISE=0.25,0.5,0.75,1.0

# name | mchmm_eval_tosca options. "v1" is the first wave's default (the paper's set without sv). The rows are
# in the order they were run; "default" is the chosen set, the v2 default preset. Rows run before the default's
# training became one k-means++ run to 1e-4 nats (the two "default+km" rows measured that change) pin the
# training they ran with (--kmeans-restarts 10 --hmm-tolerance 1e-6), so every row reproduces as written.
# The rows after "default+km1+tol1e-4" are the v3 round (docs/results.md): state counts, CSLS ranking (a
# protocol change, --csls), cos 2 theta (pcos), a second-scale shape index (si2), variance floors.
# Since the seventh session the default has a fifth row (dsi) and a tangent chord of 2 ring spacings; the rows
# on "--preset default" measured before it pin the four rows and the chord of 1 they ran with (their smoothing
# and quadric radius are the default's, which changed at the fifth session from 6 spacings and 0.3 d_K). The
# last three rows are the seventh session's: the four rows of the sixth session's default, and the new default
# without the longer chord or without dsi.
CONFIGS=(
  "paper|--preset paper"
  "v1|--preset paper --observations si,bv,0,nd"
  "v1+slope|--preset paper --observations si,bv,slope,nd"
  "v1+rslope|--preset paper --observations si,bv,rslope,nd"
  "v1+dsi|--preset paper --observations si,bv,dsi,nd"
  "slope+qr0.3|--preset paper --observations si,bv,slope,nd --curvature-radius-ratio 0.3"
  "slope+span2|--preset paper --observations si,bv,slope,nd --tangent-span 2"
  "slope+rslope5|--preset paper --observations si,bv,slope,rslope,nd"
  "slope+sm2|--preset paper --observations si,bv,slope,nd --smoothing-scale 2"
  "slope+sm4|--preset paper --observations si,bv,slope,nd --smoothing-scale 4"
  "slope+sm6|--preset paper --observations si,bv,slope,nd --smoothing-scale 6"
  "slope+sm4+qr0.3|--preset paper --observations si,bv,slope,nd --smoothing-scale 4 --curvature-radius-ratio 0.3"
  "slope+sm6+qr0.3|--preset paper --observations si,bv,slope,nd --smoothing-scale 6 --curvature-radius-ratio 0.3"
  "slope+sm8|--preset paper --observations si,bv,slope,nd --smoothing-scale 8"
  "slope+sm6+span2|--preset paper --observations si,bv,slope,nd --smoothing-scale 6 --tangent-span 2"
  "slope+rslope5+sm6|--preset paper --observations si,bv,slope,rslope,nd --smoothing-scale 6"
  "bv,slope,rslope,nd+sm6|--preset paper --observations bv,slope,rslope,nd --smoothing-scale 6"
  "slope+rho5+sm6|--preset paper --observations si,bv,slope,nd,rho --smoothing-scale 6"
  "si,bv,slope,rho+sm6|--preset paper --observations si,bv,slope,rho --smoothing-scale 6"
  "si,slope,rslope,nd+sm6+qr0.3|--preset paper --observations si,slope,rslope,nd --smoothing-scale 6 --curvature-radius-ratio 0.3"
  "si,bv,slope,rslope+sm6+qr0.3|--preset paper --observations si,bv,slope,rslope --smoothing-scale 6 --curvature-radius-ratio 0.3"
  "si,bv,slope,dsi+sm6+qr0.3|--preset paper --observations si,bv,slope,dsi --smoothing-scale 6 --curvature-radius-ratio 0.3"
  "slope+sm6+qr0.3+restarts3|--preset paper --observations si,bv,slope,nd --smoothing-scale 6 --curvature-radius-ratio 0.3 --hmm-restarts 3"
  "si,slope,rslope,nd+sm6|--preset paper --observations si,slope,rslope,nd --smoothing-scale 6"
  "si,slope,rslope,nd+sm6+qr0.2|--preset paper --observations si,slope,rslope,nd --smoothing-scale 6 --curvature-radius-ratio 0.2"
  "si,slope,rslope,nd+sm6+qr0.4|--preset paper --observations si,slope,rslope,nd --smoothing-scale 6 --curvature-radius-ratio 0.4"
  "si,slope,rslope,nd+sm8+qr0.3|--preset paper --observations si,slope,rslope,nd --smoothing-scale 8 --curvature-radius-ratio 0.3"
  "si,slope,rslope,nd+sm6+qr0.3+span2|--preset paper --observations si,slope,rslope,nd --smoothing-scale 6 --curvature-radius-ratio 0.3 --tangent-span 2"
  "si,slope,dsi,nd+sm6+qr0.3|--preset paper --observations si,slope,dsi,nd --smoothing-scale 6 --curvature-radius-ratio 0.3"
  "si,slope,rslope,dsi+sm6+qr0.3|--preset paper --observations si,slope,rslope,dsi --smoothing-scale 6 --curvature-radius-ratio 0.3"
  "default|--preset default"
  "default-no-smoothing|--preset default --smoothing-scale 0 --kmeans-restarts 10 --hmm-tolerance 1e-6 --observations si,slope,pdir,nd --tangent-span 1"
  "v1+pdir|--preset paper --observations si,bv,pdir,nd"
  "si,slope,pdir,nd+sm6+qr0.3|--preset default --observations si,slope,pdir,nd --kmeans-restarts 10 --hmm-tolerance 1e-6 --tangent-span 1"
  "si,slope,rslope,pdir+sm6+qr0.3|--preset default --observations si,slope,rslope,pdir --kmeans-restarts 10 --hmm-tolerance 1e-6 --tangent-span 1"
  "default+qr0.2|--preset default --curvature-radius-ratio 0.2 --kmeans-restarts 10 --hmm-tolerance 1e-6 --observations si,slope,pdir,nd --tangent-span 1"
  "default+qr0.25|--preset default --curvature-radius-ratio 0.25 --kmeans-restarts 10 --hmm-tolerance 1e-6 --observations si,slope,pdir,nd --tangent-span 1"
  "si,slope,pdir,dsi+sm6+qr0.3|--preset default --observations si,slope,pdir,dsi --kmeans-restarts 10 --hmm-tolerance 1e-6 --tangent-span 1"
  "si,slope,dsi,nd+sm6+qr0.2|--preset default --observations si,slope,dsi,nd --curvature-radius-ratio 0.2 --kmeans-restarts 10 --hmm-tolerance 1e-6 --tangent-span 1"
  "si,slope,pdir,er+sm6+qr0.3|--preset default --observations si,slope,pdir,er --kmeans-restarts 10 --hmm-tolerance 1e-6 --tangent-span 1"
  "si,slope,er,nd+sm6+qr0.3|--preset default --observations si,slope,er,nd --kmeans-restarts 10 --hmm-tolerance 1e-6 --tangent-span 1"
  "er,slope,pdir,nd+sm6+qr0.3|--preset default --observations er,slope,pdir,nd --kmeans-restarts 10 --hmm-tolerance 1e-6 --tangent-span 1"
  "el,slope,pdir,nd+sm6+qr0.3|--preset default --observations el,slope,pdir,nd --kmeans-restarts 10 --hmm-tolerance 1e-6 --tangent-span 1"
  "si,slope,pdir,el+sm6+qr0.3|--preset default --observations si,slope,pdir,el --kmeans-restarts 10 --hmm-tolerance 1e-6 --tangent-span 1"
  "default+km3+tol1e-4|--preset default --kmeans-restarts 3 --hmm-tolerance 1e-4 --observations si,slope,pdir,nd --tangent-span 1"
  "default+km1+tol1e-4|--preset default --kmeans-restarts 1 --hmm-tolerance 1e-4 --observations si,slope,pdir,nd --tangent-span 1"
  "default+N4|--preset default --hmm-states 4 --observations si,slope,pdir,nd --tangent-span 1"
  "default+N8|--preset default --hmm-states 8 --observations si,slope,pdir,nd --tangent-span 1"
  "default+csls5|--preset default --csls 5 --observations si,slope,pdir,nd --tangent-span 1"
  "si,slope,pdir,pcos|--preset default --observations si,slope,pdir,pcos --tangent-span 1"
  "si,slope,pcos,nd|--preset default --observations si,slope,pcos,nd --tangent-span 1"
  "si,slope,pdir,si2@0.15|--preset default --observations si,slope,pdir,si2 --si2-radius-ratio 0.15 --tangent-span 1"
  "si,slope,pdir,si2@0.6|--preset default --observations si,slope,pdir,si2 --si2-radius-ratio 0.6 --tangent-span 1"
  "si2@0.6,slope,pdir,nd|--preset default --observations si2,slope,pdir,nd --si2-radius-ratio 0.6 --tangent-span 1"
  "si,si2@0.6,slope,pdir,nd|--preset default --observations si,si2,slope,pdir,nd --si2-radius-ratio 0.6 --tangent-span 1"
  "si,slope,pdir,pcos,nd|--preset default --observations si,slope,pdir,pcos,nd --tangent-span 1"
  "default+csls10|--preset default --csls 10 --observations si,slope,pdir,nd --tangent-span 1"
  "default+vfloor1e-3|--preset default --variance-floor 1e-3 --observations si,slope,pdir,nd --tangent-span 1"
  "default+vfloor5e-2|--preset default --variance-floor 5e-2 --observations si,slope,pdir,nd --tangent-span 1"
  "si,pdir,pcos,nd|--preset default --observations si,pdir,pcos,nd --tangent-span 1"
  "four-rows|--preset default --observations si,slope,pdir,nd --tangent-span 1"
  "default-chord1|--preset default --tangent-span 1"
  "default-no-dsi|--preset default --observations si,slope,pdir,nd"
)

run_one() {
  local name="$1" opts="$2" dir="$OUT/$1"
  mkdir -p "$dir"
  echo "== $name: $opts" >&2
  # shellcheck disable=SC2086
  "$APP" --out "$dir/tosca.json" --threads "$THREADS" $opts 2> "$dir/tosca.log"
  # shellcheck disable=SC2086
  "$APP" --out "$dir/noise.json" --noise "$NOISE" --threads "$THREADS" $opts 2> "$dir/noise.log"
  echo "$opts" > "$dir/options.txt"
}

if [ "${1:-}" != "--report-only" ]; then
  [ -x "$APP" ] || { echo "error: $APP not built (bash scripts/build.sh)" >&2; exit 1; }
  for entry in "${CONFIGS[@]}"; do
    name="${entry%%|*}"; opts="${entry#*|}"
    if [ -n "${ONLY:-}" ] && [[ " $ONLY " != *" $name "* ]]; then continue; fi
    run_one "$name" "$opts"
  done
fi

python3 - "$OUT" "${CONFIGS[@]}" <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
names = [c.split("|", 1)[0] for c in sys.argv[2:]]
rows = ["| configuration | options | clean P@1 | clean P@15 | twin share of rank-1 misses | noise P@1 (mean) "
        "| noise P@15 (mean) | P@1 at sigma 0.5 | describe ms / keypoint |", "|---" * 9 + "|"]
for name in names:
    d = out / name
    if not (d / "tosca.json").exists() or not (d / "noise.json").exists():
        continue
    t = json.loads((d / "tosca.json").read_text()); n = json.loads((d / "noise.json").read_text())
    misses = sum(c.get("rank1_misses", 0) for c in t["classes"].values())
    twins = sum(c.get("rank1_misses_to_mirror_twin", 0) for c in t["classes"].values())
    levels = n["noise_levels"]
    np1 = sum(l["mean"]["p1"] for l in levels) / len(levels)
    np15 = sum(l["mean"]["p15"] for l in levels) / len(levels)
    s05 = [l["mean"]["p1"] for l in levels if abs(l["sigma"] - 0.5) < 1e-9]
    opts = (d / "options.txt").read_text().strip()
    rows.append(f"| {name} | `{opts}` | {t['mean']['p1']:.3f} | {t['mean']['p15']:.3f} | "
                f"{twins}/{misses} | {np1:.3f} | {np15:.3f} | {s05[0] if s05 else float('nan'):.3f} | "
                f"{t['seconds']['describe_ms_per_keypoint']:.1f} |")
table = "\n".join(rows) + "\n"
(out / "ABLATION.md").write_text(table)
print(table)
PY
# The table in docs/results.md, between its markers (only when it was written to the default folder).
if [ "$OUT" = "$ROOT/results/ablation" ] && [ -f "$ROOT/docs/results.md" ]; then
  python3 "$ROOT/scripts/update_doc_block.py" "$ROOT/docs/results.md" ablation "$OUT/ABLATION.md" scripts/run_ablation.sh
fi
