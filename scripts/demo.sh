#!/usr/bin/env bash
# The main job on its embedded default. Installs what is missing and builds, then:
#   1. makes a hair model (hairindex example: 2,000 strands of 32 vertices on a head-sized sphere),
#   2. writes it in every writable format (.data .hair .ply .obj .usda),
#   3. reads each file back and checks its strands, points and bounding box against the original,
#   4. makes a small procedural hairstyle database (hairindex synth: 24 styles of 2,000 strands on
#      the procedural head) and its contact sheet (db/contact-sheet.png),
#   5. indexes it (hairindex build: rough meshes, metadata and strand samples in HDF5 shards) and
#      verifies the index,
#   6. makes a video-like query from one style (hairrecon make-query: visible strands within
#      +-75 degrees, fragmented, noisy; and X_h) and retrieves it (hairrecon query, Eq. 1),
#   7. renders the queried style on the procedural head: a selfie video of 24 frames at 320 x 240
#      with its truth (hairrecon render: frames, video.mp4, cameras.json, masks, depth, 2D
#      orientation) and a turntable preview (preview.png),
#   8. reconstructs the hair from a 36-frame 480 x 360 selfie video of that style (hairrecon run
#      --index: stage A cameras, hull and depth; stage B hair masks, orientation maps, 2D and 3D
#      strands, X_h, retrieval from the index, the best style as .hair .data .usda .ply),
#   9. writes a report (report.txt) beside the outputs.
# Usage: scripts/demo.sh [OUTPUT_DIR=demo-out]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/demo-out}
build=${HAIR_BUILD_DIR:-$root/build}
"$root/scripts/build.sh"
hairindex="$build/tools/hairindex"
hairrecon="$build/tools/hairrecon"
mkdir -p "$out"
report="$out/report.txt"
tmp_report=$(mktemp "$out/.report.XXXXXX")
trap 'rm -f "$tmp_report"' EXIT

start=$(date +%s.%N)
"$hairindex" example "$out/model.hair" --strands 2000 --vertices 32 --seed 7 >/dev/null
reference=$("$hairindex" stats --json "$out/model.hair")
{
  echo "hair-toolkit demo: one hair model, every writable format, read back"
  echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)   machine: $(nproc) cores, $(uname -m)"
  echo
  printf '%-12s %-6s %8s %8s %10s  %s\n' file format strands points kB "read back"
} >"$tmp_report"
status=0
for ext in hair data ply obj usda; do
  file="$out/model.$ext"
  [ "$ext" = hair ] || "$hairindex" convert "$out/model.hair" "$file" >/dev/null
  stats=$("$hairindex" stats --json "$file")
  verdict=$(python3 - "$reference" "$stats" <<'PY'
import json, sys
ref, got = json.loads(sys.argv[1]), json.loads(sys.argv[2])
same = ref["strands"] == got["strands"] and ref["points"] == got["points"] and all(
    abs(a - b) < 1e-6 for k in ("min", "max") for a, b in zip(ref["bounding_box"][k], got["bounding_box"][k]))
print(("same geometry" if same else "DIFFERS") + " %s %s %s" % (got["format"], got["strands"], got["points"]))
PY
)
  read -r word1 word2 format strands points <<<"$verdict"
  [ "$word1 $word2" = "same geometry" ] || status=1
  printf '%-12s %-6s %8s %8s %10s  %s\n' "model.$ext" "$format" "$strands" "$points" \
    "$(( $(stat -c %s "$file") / 1000 ))" "$word1 $word2" >>"$tmp_report"
done
synth_line=$("$hairindex" synth -o "$out/db" --count 24 --strands 2000 --vertices 32 --seed 1 2>/dev/null)
"$hairindex" sheet "$out/db" -o "$out/db/contact-sheet.png" --grid 4 --size 160 >/dev/null
build_line=$("$hairindex" build "$out/db" -o "$out/index" --styles-per-shard 12 2>/dev/null)
verify_line=$("$hairindex" verify "$out/index")
query_made=$("$hairrecon" make-query --index "$out/index" --style 5 -o "$out/query.ply" --hull-output "$out/query-hull.obj" --seed 3)
query_ranked=$("$hairrecon" query --index "$out/index" --strands "$out/query.ply" --hull "$out/query-hull.obj" -k 5)
style_file="$out/db/$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['styles'][5]['file'])" "$out/db/manifest.json")"
render_line=$("$hairrecon" render "$style_file" --path selfie --frames 36 --width 480 --height 360 -o "$out/scene" 2>/dev/null)
# Reconstruction from the rendered video: stage A (frames, masks, COLMAP cameras, head frame, hull,
# depth) and stage B (hair masks, strands, retrieval from the index, deformation, the hair files).
run_report=$("$hairrecon" run "$out/scene/video.mp4" --index "$out/index" -o "$out/run" 2>/dev/null) || { echo "demo: hairrecon run failed (see $out/run/run.json)" >&2; status=1; }
preview_line=$("$hairrecon" render "$style_file" --preview -o "$out/preview" 2>/dev/null)
# Hair masks alone, for a photo: the project's trained network on one rendered frame.
segment_line=$("$hairrecon" segment "$out/scene/frames/frame-00018.png" -o "$out/segment" 2>/dev/null) || { echo "demo: hairrecon segment failed" >&2; status=1; }
end=$(date +%s.%N)
{
  echo
  echo "procedural database: $synth_line"
  echo "  head: db/head/head.obj (with roots.obj, head.json: 66 landmarks), manifest: db/manifest.json"
  echo "  contact sheet: db/contact-sheet.png"
  echo "index: $build_line"
  echo "  $verify_line"
  "$hairindex" info "$out/index" | sed 's/^/  /'
  echo
  echo "retrieval: $query_made"
  echo "$query_ranked" | sed 's/^/  /'
  echo
  echo "rendered scene: $render_line"
  echo "  frames/, video.mp4 (H.264), cameras.json, truth/ (hair and person masks, depth, 2D orientation)"
  echo "turntable preview: $preview_line; preview/preview.png"
  echo "hair masks alone: $segment_line"
  echo "  segment/frame-00018-{hair,mask}.png, segment/frame-00018-overlay.jpg, segment/segment.json"
  echo
  echo "reconstruction from scene/video.mp4 (the true style is style 5 of the index):"
  echo "$run_report" | sed 's/^/  /'
  [ -f "$out/run/retrieval.json" ] && python3 -c "
import json, sys
ranked = json.load(open(sys.argv[1]))['ranked']
rank = [i + 1 for i, r in enumerate(ranked) if r['style_id'] == 5]
print('  the true style (5): ' + ('rank %d of the %d ranked' % (rank[0], len(ranked)) if rank else 'not among the %d ranked' % len(ranked)))" "$out/run/retrieval.json"
  echo "  run/cameras.json (head frame), run/hull.ply, run/masks/, run/depth/, run/preview.png (stage A)"
  [ -f "$out/run/run.json" ] && python3 -c "
import json, sys
p = json.load(open(sys.argv[1]))['hair']['parameters']['segmentation']
print('  hair masks by ' + ('the network ' + p['network'].split('/')[-1] if p['network'] else 'the graph cut'))" "$out/run/run.json"
  echo "  run/hair_masks/, run/strands_2d/ (orientation maps, traced strands), run/query_strands.ply, run/hair_hull.ply (X_h),"
  [ -f "$out/run/deformation.json" ] && python3 -c "
import json, sys
d = json.load(open(sys.argv[1]))
best = d['ranked'][0]
print('  after deformation: style %d (retrieval rank %d), %s, %.1f mm from the query strands' % (best['style_id'], best['retrieval_rank'],
      'deformed' if best['deformed'] else 'undeformed (its deformation moved it away from the query strands)', best['ranked_by_m'] * 1000))" "$out/run/deformation.json"
  echo "  run/retrieval.json, run/deformation.json, run/retrieved.{hair,data,usda,ply} (retrieval's best, undeformed),"
  echo "  run/rough_mesh.ply, run/registered_mesh.ply, run/corrected_mesh.ply (M_i, M_i', M_i''),"
  [ -f "$out/run/run.json" ] && python3 -c "
import json, sys
g = json.load(open(sys.argv[1]))['hair'].get('regrowth', {}).get('regrown')
if g: print('  regrown from the scalp through the orientation field: %d strands of %d roots, %.1f cm mean, %d vertices inside the head' % (
    g['strands'], g['roots'], g['mean_length_m'] * 100, g['vertices_inside_head']))" "$out/run/run.json"
  echo "  run/orientation_field.vdb (the local deformation's field, OpenVDB),"
  echo "  run/hair.{hair,data,usda,ply} (the output hair, regrown and coloured), run/run.json (stage B)"
  echo
  echo "statistics of model.hair:"
  "$hairindex" stats "$out/model.hair" | sed 's/^/  /'
  echo
  python3 -c "print('total time: %.2f s' % ($end - $start))"
  echo "look at the run: open $out/run/report.html in a browser (frames beside the result, masks, strands, styles, a 3D view);"
  echo "in Blender: blender --python tools/blender/import_run.py -- $out/run (the hair as a Curves object on its head;"
  echo "  scripts/build-blender-addon.sh makes the add-on's zip); model.usda in usdview or a Blender built with USD"
  echo "  (Debian's Blender 3.4 is not; README, \"Opening the outputs\")."
} >>"$tmp_report"
mv "$tmp_report" "$report"
trap - EXIT
cat "$report"
echo
echo "outputs in $out"
exit $status
