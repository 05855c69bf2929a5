#!/usr/bin/env bash
# Installs what is missing, then configures and builds the Release tree in build/ (or
# $HAIR_BUILD_DIR). Used by demo.sh and test.sh; quiet unless something fails.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${HAIR_BUILD_DIR:-$root/build}
"$root/scripts/install-deps.sh"
log="$build.log"
if ! { cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >"$log" 2>&1 &&
       cmake --build "$build" -j "${HAIR_JOBS:-$(nproc)}" >>"$log" 2>&1; }; then
  tail -n 60 "$log" >&2
  echo "build: failed; the full log is $log" >&2
  exit 1
fi
if grep -q "warning:" "$log"; then
  grep -A3 "warning:" "$log" >&2
  echo "build: the build has compiler warnings (see $log); the project builds with none" >&2
  exit 1
fi
