#!/usr/bin/env bash
# Builds the Blender add-on zip (Edit > Preferences > Add-ons > Install... takes it).
# Usage: scripts/build-blender-addon.sh [OUT.zip]   (default: build/hair_toolkit_import.zip)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/build/hair_toolkit_import.zip}
mkdir -p "$(dirname "$out")"
python3 - "$root/tools/blender/hair_toolkit_import" "$out" <<'PY'
import os, sys, zipfile
source, out = sys.argv[1], sys.argv[2]
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for name in sorted(os.listdir(source)):
        if name.endswith(".py"):
            # Fixed timestamps: the same sources give the same zip.
            info = zipfile.ZipInfo("hair_toolkit_import/" + name, date_time=(2026, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            with open(os.path.join(source, name), "rb") as f:
                z.writestr(info, f.read())
os.replace(tmp, out)
print("blender add-on: " + out)
PY
