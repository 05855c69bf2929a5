#!/usr/bin/env bash
# Runs every libFuzzer target for a bounded time, seeded from the real files in ../shared/data
# (when present) and from small files the toolkit writes.
# Usage: scripts/fuzz.sh FUZZ_BUILD_DIR [SECONDS_PER_TARGET=30] [HAIRINDEX_BINARY]
# Prints one line per target and exits non-zero if any target found a crash.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:?usage: scripts/fuzz.sh FUZZ_BUILD_DIR [SECONDS] [HAIRINDEX]}
seconds=${2:-30}
hairindex=${3:-}
shared="$root/../shared/data"
work=$(mktemp -d "${TMPDIR:-/tmp}/hair-fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT

# Seeds the toolkit writes: a small example in every writable format.
mkdir -p "$work/generated"
# Small photos for the photo decoder, and a cap on the pixels OpenCV allocates for a header's
# claimed size (OpenCV's variable; DecodePhoto refuses more than 100 megapixels in a JPEG, PNG or
# BMP header itself), so a fuzzed TIFF or WebP header asking for gigapixels fails instead of
# exhausting memory.
export OPENCV_IO_MAX_IMAGE_PIXELS=16777216
if command -v ffmpeg >/dev/null; then
  ffmpeg -loglevel error -f lavfi -i testsrc=size=16x12 -frames:v 1 "$work/generated/photo.png" || true
  ffmpeg -loglevel error -f lavfi -i testsrc=size=16x12 -frames:v 1 "$work/generated/photo.jpg" || true
fi
if [ -n "$hairindex" ] && [ -x "$hairindex" ]; then
  for ext in data hair ply obj usda; do
    "$hairindex" example "$work/generated/example.$ext" --strands 12 --vertices 6 >/dev/null
  done
fi

seed_files() {  # seed_files TARGET -> paths of seeds for it
  local pattern
  case "$1" in
    usc_data) pattern='*.data' ;;
    cem_yuksel_hair) pattern='*.hair' ;;
    ply_strands) pattern='*.ply' ;;
    obj_strands) pattern='*.obj' ;;
    tressfx) pattern='*.tfx' ;;
    ct2hair_bin) pattern='*.bin' ;;
    usda_curves) pattern='*.usda' ;;
    numpy_strands) pattern='*.npy' ;;
    detect_and_read) pattern='*' ;;
    cameras_json) pattern='*.json' ;;
    photo) pattern='photo.*' ;;
  esac
  # Keep seeds small so that each run explores more inputs per second.
  find "$work/generated" "$shared/strands" -type f -name "$pattern" -size -200k ! -name '*.txt' ! -name '*.md' 2>/dev/null | head -n 40
}

failed=0
passed=0
for target in "$build"/tests/fuzz/fuzz_*; do
  [ -x "$target" ] || continue
  name=$(basename "$target"); name=${name#fuzz_}
  corpus="$work/corpus-$name"
  mkdir -p "$corpus"
  while IFS= read -r seed; do cp "$seed" "$corpus/"; done < <(seed_files "$name")
  if [ "$name" = cameras_json ]; then
    printf '{"width":4,"height":4,"fx":2,"fy":2,"cx":1.5,"cy":1.5,"frames":[{"file":"a.png","index":0,"time":0,"world_to_camera":[[1,0,0,0],[0,1,0,0],[0,0,1,2],[0,0,0,1]]}]}' > "$corpus/seed.json"
  fi
  log="$work/$name.log"
  if "$target" "$corpus" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=10 \
      -artifact_prefix="$work/$name-" >"$log" 2>&1; then
    runs=$(grep -Eo 'Done [0-9]+ runs' "$log" | tail -n 1 | grep -Eo '[0-9]+' || echo "?")
    printf 'fuzz %-18s ok: %s runs in %ss, %s seeds\n' "$name" "$runs" "$seconds" "$(ls "$corpus" | wc -l)"
    passed=$((passed + 1))
  else
    printf 'fuzz %-18s FAILED; last lines of its log:\n' "$name"
    tail -n 30 "$log"
    mkdir -p "$root/fuzz-artifacts" && cp "$work/$name-"* "$root/fuzz-artifacts/" 2>/dev/null || true
    failed=$((failed + 1))
  fi
done
echo "fuzz: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
