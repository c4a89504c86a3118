#!/usr/bin/env bash
# Library-size curve of issue #17: the seed-1 benchmark scenes (the 5-model library of run_recognition.sh) are
# recognised with libraries of 5, 10 and 20 models, the scene models plus distractors from ../shared/data/models
# that never appear in a scene, so every extra model can only cost time and add false positives. Writes
# OUT/table.md (rate at <= 84% occlusion, 84-92%, false positives, seconds per scene) and one JSON per size.
# Usage: scripts/run_library_size.sh BUILD_DIR OUT_DIR [extra mchmm_eval_recognition options]
# Environment: SCENES (default 10: the first scenes of seed 1), SIZES (default "5 10 20").
set -euo pipefail
BUILD=${1:?build dir}
OUT=${2:?output dir}
shift 2
SCENE_MODELS=(armadillo bull dino homer parasaurolophus_6700)
# Distractors in a fixed order (alphabetical, the scene models left out).
DISTRACTORS=(ChineseDragon-10kv anchor_dense blade boeing camel couplingdown cow diplodocus elephant fandisk lion man
             mannequin-devil mech-holes-shark mushroom rotor_small triceratops turbine)
SCENES=${SCENES:-10}
SIZES=${SIZES:-"5 10 20"}
mkdir -p "$OUT"
if [ ! -f "$OUT/scenes/scene_000.json" ]; then
  "$BUILD/apps/mchmm_make_scenes" --models "${SCENE_MODELS[@]}" --count "$SCENES" --seed 1 -o "$OUT/scenes"
fi
for size in $SIZES; do
  extra=$((size - ${#SCENE_MODELS[@]}))
  if ((extra < 0 || extra > ${#DISTRACTORS[@]})); then
    echo "error: library size $size must be within ${#SCENE_MODELS[@]}..$((${#SCENE_MODELS[@]} + ${#DISTRACTORS[@]}))" >&2
    exit 2
  fi
  echo "=== library of $size models"
  # A cache per size, so that each run describes its whole library (its time is in the table).
  start=$SECONDS
  "$BUILD/apps/mchmm_eval_recognition" --scenes "$OUT/scenes" --models "${SCENE_MODELS[@]}" "${DISTRACTORS[@]:0:extra}" \
    --no-baseline --max-scenes "$SCENES" --out "$OUT/library_$size.json" --cache "$OUT/model_cache_$size" "$@" 2>&1 |
    grep -E "rate|false|error" || true
  echo $((SECONDS - start)) > "$OUT/library_$size.wall"
done
python3 - "$OUT" $SIZES <<'PY'
import json, os, sys
out, sizes = sys.argv[1], sys.argv[2:]
rows = ["| library models | rate at <= 84% occlusion | 84-92% | false positives | s per scene | of which matching | "
        "whole run s (library description included) |", "|---|---|---|---|---|---|---|"]
for n in sizes:
    r = json.load(open(os.path.join(out, f"library_{n}.json")))
    wall = float(open(os.path.join(out, f"library_{n}.wall")).read())
    rows.append(f"| {n} | {r['rate_le_84']:.3f} ({r['instances_le_84']}) | {r['rate_84_92']:.3f} ({r['instances_84_92']}) | "
                f"{r['false_positives']} | {r['seconds_per_scene']:.1f} | "
                f"{r['seconds_breakdown_per_scene']['matching']:.1f} | {wall:.0f} |")
table = "\n".join(rows)
print(table)
open(os.path.join(out, "table.md"), "w").write(table + "\n")
PY
