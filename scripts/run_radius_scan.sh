#!/usr/bin/env bash
# Tunes every descriptor's support radius on TOSCA (docs/results.md, "Every descriptor at its best radius"): the
# four classes through mchmm_eval_tosca, the same keypoints (MC-HMM's saliency keypoints at d_K) and each
# descriptor at F d_K for F in SCALES, so each baseline gets the radius its best user would pick on this data, as
# MC-HMM's settings were picked on it. FPFH is scanned only up to F = 1 (its cost grows with F^4: ~0.4 s per
# keypoint at F = 0.75). Writes results/radius_scan/<F>/ and the "radius_scan" block of docs/results.md: mean P@1
# per descriptor and scale, and each descriptor's best scale (the one that run_baselines.sh then uses).
# About 2 to 8 minutes per scale on 2 cores.
#   PCL_MCHMM_BUILD_DIR  build directory with mchmm_eval_tosca (default ./build)
#   THREADS              OpenMP threads (default: nproc)
#   SCALES               space-separated scales (default "0.15 0.25 0.35 0.5 0.6 0.75 1 1.5 2")
# Usage: bash scripts/run_radius_scan.sh [--report-only]
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
OUT="${RADIUS_SCAN_OUT:-$ROOT/results/radius_scan}"
APP="$BUILD_DIR/apps/mchmm_eval_tosca"
SCALES="${SCALES:-0.15 0.25 0.35 0.5 0.6 0.75 1 1.5 2}"

if [ "${1:-}" != "--report-only" ]; then
  [ -x "$APP" ] || { echo "error: $APP not built (bash scripts/build.sh)" >&2; exit 1; }
  for F in $SCALES; do
    names="mchmm gsi emd shot spin rops"
    if python3 -c "import sys; sys.exit(0 if float('$F') <= 1 else 1)"; then names="$names fpfh"; fi
    list=$(for n in $names; do printf '%s:%s,' "$n" "$F"; done)
    echo "== scale $F: $names" >&2
    mkdir -p "$OUT/$F"
    "$APP" --descriptor "$(echo $names | tr ' ' ,)" --out-dir "$OUT/$F" --radius-scale "${list%,}" \
      --threads "$THREADS" > "$OUT/$F/stdout.txt" 2> "$OUT/$F/log.txt"
  done
fi

python3 - "$OUT" > "$OUT/BLOCK.md" <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
names = ["mchmm", "gsi", "emd", "shot", "fpfh", "spin", "rops"]
scales = sorted((p.name for p in out.iterdir() if p.is_dir()), key=float)
p1, tuned = {}, []
for f in scales:
    for n in names:
        r = out / f / f"RESULT_{n}.json"
        if r.exists():
            d = json.loads(r.read_text())
            p1[(n, f)] = (d["mean"]["p1"], {c: v["p1"] for c, v in d["classes"].items()})
print("| descriptor | " + " | ".join(f"{f} d_K" for f in scales) + " | best scale | per class at best (cat / centaur / david / dog) |")
print("|---|" + "---|" * (len(scales) + 2))
for n in names:
    row = [p1.get((n, f)) for f in scales]
    if not any(row):
        continue
    best = max((f for f in scales if (n, f) in p1), key=lambda f: p1[(n, f)][0])
    cells = [("**%.3f**" if f == best else "%.3f") % p1[(n, f)][0] if (n, f) in p1 else "–" for f in scales]
    per = p1[(n, best)][1]
    print(f"| {n} | " + " | ".join(cells) + f" | {best} | " +
          " / ".join("%.2f" % per[c] for c in ["cat", "centaur", "david", "dog"]) + " |")
    if n != "mchmm":
        tuned.append(f"{n}:{best}")
print(f"\nThe best scales as scripts/run_baselines.sh takes them (its TUNED default must match): `{','.join(tuned)}`")
PY
cat "$OUT/BLOCK.md"
python3 "$ROOT/scripts/update_doc_block.py" "$ROOT/docs/results.md" radius_scan "$OUT/BLOCK.md" \
  scripts/run_radius_scan.sh
