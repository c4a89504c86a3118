#!/usr/bin/env bash
# Held-out check of the descriptor defaults on meshes they were never tuned on: the noise protocol of
# mchmm_eval_tosca (keypoints from the clean mesh, seeded Gaussian vertex noise, ground truth by vertex index)
# on models of $PCL_MCHMM_DATA_DIR/models, with the noise scaled to each model's size: sigma = s x diagonal / 235
# for s in 0.1, 0.5, 1.0 (235 is david0's diagonal, so s is in david0's TOSCA units). At s = 0.1 the surface is
# nearly clean and most rank-1 misses are the model's own left/right twins.
#   PCL_MCHMM_BUILD_DIR  build directory with mchmm_eval_tosca (default ./build)
#   THREADS              OpenMP threads (default: nproc)
# Usage: bash scripts/run_heldout.sh [NAME "OPTIONS"]...   (default: v1 and the default preset)
# Writes results/heldout/<NAME>/<model>.json and results/heldout/HELDOUT.md (mean P@1 / P@15 per noise level).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
OUT="${HELDOUT_OUT:-$ROOT/results/heldout}"
APP="$BUILD_DIR/apps/mchmm_eval_tosca"
MODELS=(armadillo camel diplodocus lion man mannequin-devil ChineseDragon-10kv)
LEVELS=(0.1 0.5 1.0)
[ -x "$APP" ] || { echo "error: $APP not built (bash scripts/build.sh)" >&2; exit 1; }
if [ $# -eq 0 ]; then
  set -- v1 "--preset paper --observations si,bv,0,nd" default "--preset default"
fi
mkdir -p "$OUT/data"
for model in "${MODELS[@]}"; do
  ln -sf "$PCL_MCHMM_DATA_DIR/models/$model.off" "$OUT/data/${model}0.off"
done
while [ $# -ge 2 ]; do
  name="$1"; opts="$2"; shift 2
  mkdir -p "$OUT/$name"
  echo "$opts" > "$OUT/$name/options.txt"
  for model in "${MODELS[@]}"; do
    diag=$(python3 - "$OUT/data/${model}0.off" <<'PY'
import sys
lines = (l for l in open(sys.argv[1]) if l.strip() and not l.startswith("#"))
assert next(lines).strip() == "OFF"
nv = int(next(lines).split()[0])
pts = [tuple(map(float, next(lines).split()[:3])) for _ in range(nv)]
lo = [min(p[k] for p in pts) for k in range(3)]; hi = [max(p[k] for p in pts) for k in range(3)]
print(sum((h - l) ** 2 for h, l in zip(hi, lo)) ** 0.5)
PY
)
    sigmas=$(python3 -c "print(','.join('%.6g' % (float(s) * $diag / 235.0) for s in '${LEVELS[*]}'.split()))")
    echo "== $name $model (diagonal $diag, sigma $sigmas)" >&2
    # shellcheck disable=SC2086
    "$APP" --data "$OUT/data" --noise-class "$model" --noise "$sigmas" --out "$OUT/$name/$model.json" \
      --threads "$THREADS" $opts 2> "$OUT/$name/$model.log"
  done
done
python3 - "$OUT" "${LEVELS[@]}" <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1]); levels = sys.argv[2:]
rows = ["| configuration | options | " + " | ".join(f"s = {s} P@1 / P@15" for s in levels) + " | models |",
        "|---|---|" + "---|" * len(levels) + "---|"]
for d in sorted(p for p in out.iterdir() if p.is_dir() and p.name != "data"):
    runs = [json.loads(f.read_text()) for f in sorted(d.glob("*.json"))]
    if not runs:
        continue
    cells = []
    for k in range(len(levels)):
        p1 = sum(r["noise_levels"][k]["mean"]["p1"] for r in runs) / len(runs)
        p15 = sum(r["noise_levels"][k]["mean"]["p15"] for r in runs) / len(runs)
        cells.append(f"{p1:.3f} / {p15:.3f}")
    rows.append(f"| {d.name} | `{(d / 'options.txt').read_text().strip()}` | " + " | ".join(cells) + f" | {len(runs)} |")
table = "\n".join(rows) + "\n"
(out / "HELDOUT.md").write_text(table)
print(table)
PY
# The table in docs/results.md, between its markers (only when it was written to the default folder).
if [ "$OUT" = "$ROOT/results/heldout" ] && [ -f "$ROOT/docs/results.md" ]; then
  python3 "$ROOT/scripts/update_doc_block.py" "$ROOT/docs/results.md" heldout "$OUT/HELDOUT.md" scripts/run_heldout.sh
fi
