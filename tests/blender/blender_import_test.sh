#!/usr/bin/env bash
# The Blender add-on on a real run folder (the end-to-end test's, kept for this test): installed
# from its zip and enabled, then the run imported headless; the curve and point counts of
# hair.hair, hair.data and hair.ply against `hairindex stats`; the head and the cameras; one
# small Cycles picture of the hair on the head, which must not be blank (import_run.py measures
# how much of it differs from the background).
# Usage: blender_import_test.sh HAIRINDEX RUN_DIR PICTURE.png   Exit: 0 pass, 1 fail, 77 skipped.
set -uo pipefail
hairindex=$1 run=$2 picture=$3
root=$(cd "$(dirname "$0")/../.." && pwd)
command -v blender >/dev/null || { echo "SKIPPED: no blender (scripts/install-deps.sh --tests installs Debian's)"; exit 77; }
[ -f "$run/hair.hair" ] || { echo "FAILED: $run/hair.hair missing (the end-to-end test keeps its run there)"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
status=0
fail() { echo "FAILED: $*"; status=1; }

# Installable from the zip, and then registered: the import operators exist.
"$root/scripts/build-blender-addon.sh" "$tmp/hair_toolkit_import.zip" >/dev/null || fail "the add-on zip was not built"
BLENDER_USER_SCRIPTS="$tmp/scripts" BLENDER_USER_CONFIG="$tmp/config" blender -b --factory-startup --python-expr "
import bpy, sys
bpy.ops.preferences.addon_install(filepath='$tmp/hair_toolkit_import.zip')
bpy.ops.preferences.addon_enable(module='hair_toolkit_import')
ok = hasattr(bpy.ops.import_curves, 'hair_toolkit_strands') and hasattr(bpy.ops.import_scene, 'hair_toolkit_run')
print('ADDON ' + ('ENABLED' if ok else 'MISSING'))
" >"$tmp/install.log" 2>&1
grep -q "ADDON ENABLED" "$tmp/install.log" || { cat "$tmp/install.log"; fail "the add-on did not install from its zip and register its operators"; }

for hair in hair.hair hair.data hair.ply; do
  args=()
  [ "$hair" = hair.hair ] && args=(--cameras --render "$picture" --size 256 --samples 16)
  if ! blender -b --factory-startup --python "$root/tools/blender/import_run.py" -- "$run" --hair "$hair" --json "$tmp/$hair.json" "${args[@]}" >"$tmp/$hair.log" 2>&1; then
    tail -20 "$tmp/$hair.log"; fail "import of $hair"; continue
  fi
  "$hairindex" stats "$run/$hair" --json >"$tmp/$hair.stats.json" || { fail "hairindex stats $hair"; continue; }
  python3 - "$tmp/$hair.json" "$tmp/$hair.stats.json" "$run" "$hair" <<'PY' || status=1
import json, os, sys
imported, stats, run, hair = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3], sys.argv[4]
h = imported["hair"]
print("%s: %d curves, %d points in Blender; hairindex stats: %d strands, %d points; import %.2f s" % (
    hair, h["curves"], h["points"], stats["strands"], stats["points"], imported["seconds"]))
bad = []
if h["curves"] != stats["strands"] or h["points"] != stats["points"]:
    bad.append("the counts differ")
if h["coloured"] != (hair != "hair.data" and stats["attributes"]["color"]):
    bad.append("colour: imported %s, the file has %s" % (h["coloured"], stats["attributes"]["color"]))
if os.path.exists(os.path.join(run, "head.obj")) and imported.get("head", {}).get("faces", 0) < 1000:
    bad.append("the head was not imported")
if hair == "hair.hair":
    frames = len(json.load(open(os.path.join(run, "cameras.json")))["frames"])
    if imported.get("cameras") != frames:
        bad.append("%s cameras imported of %d" % (imported.get("cameras"), frames))
    r = imported["render"]
    print("head %s, %s cameras; picture %s: %.1f s, %.0f%% of it drawn" % (imported.get("head"), imported.get("cameras"), r["file"], r["seconds"], 100 * r["drawn_fraction"]))
    # The hair on the head fills 15% of this frame (measured); a render of nothing, none.
    if r["drawn_fraction"] < 0.05:
        bad.append("the picture is blank")
for b in bad:
    print("FAILED: %s: %s" % (hair, b))
sys.exit(1 if bad else 0)
PY
done

[ $status -eq 0 ] && echo "blender import: passed"
exit $status
