#!/usr/bin/env bash
# Multi-view registration benchmark of issue #18: synthetic turntable scan sets (mchmm_make_multiview: the virtual
# range scanner of recognition/, exact ground truth) of several models, plus the 10 Stanford bunny scans, each
# registered by mchmm_register with the same defaults; prints and writes a per-object table (OUT/table.md).
# Usage: scripts/run_multiview.sh BUILD_DIR OUT_DIR [extra mchmm_register options]
# Environment: OBJECTS (default "armadillo bull cow dino elephant homer triceratops"), VIEWS (12), BUNNY (1 = also
# the bunny), ICP (1 = --icp), SETS (folder of the generated sets, default OUT_DIR/sets; existing sets are reused),
# BASELINES (default "open3d": Open3D's pipeline in the same run, when the build has Open3D; "" = MC-HMM only;
# "open3d,prerejective" adds PCL's SampleConsensusPrerejective), REPORT_ONLY (1 = rebuild the table from OUT_DIR).
set -euo pipefail
BUILD=${1:?build dir}
OUT=${2:?output dir}
shift 2
DATA=${PCL_MCHMM_DATA_DIR:-$(dirname "$0")/../../shared/data}
OBJECTS=${OBJECTS:-"armadillo bull cow dino elephant homer triceratops"}
VIEWS=${VIEWS:-12}
SETS=${SETS:-$OUT/sets}
ICP_FLAG=()
if [ "${ICP:-1}" = 1 ]; then ICP_FLAG=(--icp); fi
BASELINES=${BASELINES-open3d}
BASELINE_FLAG=()
if [ -n "$BASELINES" ]; then BASELINE_FLAG=(--baseline "$BASELINES"); fi
mkdir -p "$OUT" "$SETS"
for obj in $OBJECTS; do
  [ "${REPORT_ONLY:-0}" = 1 ] && break
  if [ ! -f "$SETS/$obj/truth.conf" ]; then
    "$BUILD/apps/mchmm_make_multiview" --model "$obj" --views "$VIEWS" -o "$SETS/$obj" 2>&1 | tail -1
  fi
  echo "=== $obj"
  # shellcheck disable=SC2046
  /usr/bin/time -f "%e s wall" "$BUILD/apps/mchmm_register" $(cat "$SETS/$obj/views.txt") --conf "$SETS/$obj/truth.conf" \
    --viewpoint 0,0,0 -o "$OUT/$obj" --threads "${THREADS:-2}" "${ICP_FLAG[@]}" "${BASELINE_FLAG[@]}" "$@" 2>&1 | grep -E "mchmm:|s wall|error" \
    || echo "$obj: mchmm_register failed (the table shows no result)"
done
if [ "${BUNNY:-1}" = 1 ] && [ "${REPORT_ONLY:-0}" != 1 ]; then
  B=$DATA/stanford/bunny
  V=""
  for v in bun000 bun045 bun090 bun180 bun270 bun315 chin ear_back top2 top3; do V="$V $B/$v.ply"; done
  echo "=== bunny"
  # shellcheck disable=SC2086
  /usr/bin/time -f "%e s wall" "$BUILD/apps/mchmm_register" $V --conf "$B/bun.conf" -o "$OUT/bunny" --threads "${THREADS:-2}" \
    --grid-stride 2 "${ICP_FLAG[@]}" "${BASELINE_FLAG[@]}" "$@" 2>&1 | grep -E "mchmm:|s wall|error" || echo "bunny: mchmm_register failed"
fi
python3 - "$OUT" $OBJECTS $( [ "${BUNNY:-1}" = 1 ] && echo bunny ) <<'PY'
import json, os, sys
out, objects = sys.argv[1], sys.argv[2:]
rows = ["| object | method | views reached | overlapping pairs < 5° before ICP | wrong edges kept (in tree) | "
        "edges dropped by cycles (open3d: pose graph) / surface | keypoints per view | max view error (rot °, trans at centroid mm) | s |",
        "|---|---|---|---|---|---|---|---|---|"]
def runs(o):
    # One method: OUT/o/summary.json; several: OUT/o/<method>/summary.json (MC-HMM first).
    single = os.path.join(out, o, "summary.json")
    if os.path.exists(single):
        return [("mchmm", single)]
    d = os.path.join(out, o)
    found = sorted(m for m in (os.listdir(d) if os.path.isdir(d) else [])
                   if os.path.exists(os.path.join(d, m, "summary.json")))
    found.sort(key=lambda m: m != "mchmm")
    return [(m, os.path.join(d, m, "summary.json")) for m in found]
for o, (m, p) in ((o, r) for o in objects for r in (runs(o) or [(None, None)])):
    if p is None:
        rows.append(f"| {o} | | (no result) | | | | | | |"); continue
    s = json.load(open(p)); g = s["global"]
    kp = [v.get("keypoints", 0) for v in s["per_view"]]
    kp = "—" if m in ("open3d", "prerejective") else f"{min(kp)}–{max(kp)}"  # dense methods
    rot = g.get("max_rot_err_deg"); tr = g.get("max_centroid_err_mm")
    if rot is None:  # not every view reached: the errors of those that were
        rot = g.get("max_rot_err_reached_deg"); tr = g.get("max_centroid_err_reached_mm")
        err = "—" if rot is None else f"{rot:.2f} / " + ("—" if tr is None else f"{tr:.2f}") + " (reached views)"
    else:
        err = f"{rot:.2f} / {tr:.2f}"
    rows.append(f"| {o} | {m} | {g['reached_views']}/{s['views']} | {g.get('overlapping_pairs_within_5deg')}/"
                f"{g.get('overlapping_pairs')} | {g.get('wrong_edges_kept')} ({g.get('wrong_edges_in_tree')}) | "
                f"{g['edges_contradicted']} / {g['pairs_rejected_by_surface_check']} | {kp} | {err} | "
                f"{s['seconds']:.0f} |")
table = "\n".join(rows)
print(table)
open(os.path.join(out, "table.md"), "w").write(table + "\n")
PY
