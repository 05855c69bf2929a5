#!/usr/bin/env bash
# Runs every test: installs what is missing, builds the Release tree and runs its tests (unit,
# end-to-end, real-data), builds the formats layer with AddressSanitizer and
# UndefinedBehaviorSanitizer (clang) and runs its tests there, then runs every libFuzzer target
# for HAIR_FUZZ_SECONDS (default 30) seconds. Ends with one summary line "tests: N passed, N failed".
# Usage: scripts/test.sh
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${HAIR_BUILD_DIR:-$root/build}
sanitize_build=${HAIR_SANITIZE_BUILD_DIR:-$root/build-sanitize}
fuzz_seconds=${HAIR_FUZZ_SECONDS:-30}
passed=0
failed=0
skipped=0

# ctest_counts LOG -> adds its "N% tests passed, F tests failed out of T" and skips to the totals.
ctest_counts() {
  local line total bad skip
  line=$(grep -E 'tests passed, [0-9]+ tests failed out of [0-9]+' "$1" | tail -n 1)
  if [ -z "$line" ]; then failed=$((failed + 1)); return; fi
  total=$(sed -E 's/.*out of ([0-9]+).*/\1/' <<<"$line")
  bad=$(sed -E 's/.* ([0-9]+) tests failed.*/\1/' <<<"$line")
  skip=$(grep -c '(Skipped)' "$1" || true)
  passed=$((passed + total - bad - skip))
  failed=$((failed + bad))
  skipped=$((skipped + skip))
}

echo "== dependencies (with the tests' own: training, Blender, Chromium) =="
"$root/scripts/install-deps.sh" --tests || { echo "tests: 0 passed, 1 failed"; exit 1; }

echo "== build (Release) =="
"$root/scripts/build.sh" || { echo "tests: 0 passed, 1 failed"; exit 1; }

echo "== tests (Release) =="
ctest --test-dir "$build" --output-on-failure -j "${HAIR_JOBS:-$(nproc)}" 2>&1 | tee "$build/ctest.log" | grep -E "tests passed|\*\*\*|\(Skipped\)|\(Failed\)" || true
ctest_counts "$build/ctest.log"

echo "== tests (formats under AddressSanitizer + UndefinedBehaviorSanitizer) =="
sanitize_log="$sanitize_build.log"
if CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$sanitize_build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHAIR_FORMATS_ONLY=ON \
     -DHAIR_BUILD_FUZZERS=ON -DHAIR_SANITIZE=address,undefined >"$sanitize_log" 2>&1 &&
   cmake --build "$sanitize_build" -j "${HAIR_JOBS:-$(nproc)}" >>"$sanitize_log" 2>&1; then
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir "$sanitize_build" --output-on-failure -j "${HAIR_JOBS:-$(nproc)}" 2>&1 | tee "$sanitize_build/ctest.log" | grep -E "tests passed|\*\*\*|\(Skipped\)|\(Failed\)|runtime error|AddressSanitizer" || true
  ctest_counts "$sanitize_build/ctest.log"
  echo "== fuzzing (${fuzz_seconds} s per reader) =="
  fuzz_log="$sanitize_build/fuzz.log"
  "$root/scripts/fuzz.sh" "$sanitize_build" "$fuzz_seconds" "$build/tools/hairindex" 2>&1 | tee "$fuzz_log" | grep -E "^fuzz" || true
  fuzz_line=$(grep -E '^fuzz: [0-9]+ passed, [0-9]+ failed' "$fuzz_log" | tail -n 1)
  if [ -n "$fuzz_line" ]; then
    passed=$((passed + $(sed -E 's/fuzz: ([0-9]+) passed.*/\1/' <<<"$fuzz_line")))
    failed=$((failed + $(sed -E 's/.* ([0-9]+) failed/\1/' <<<"$fuzz_line")))
  else
    failed=$((failed + 1))
  fi
else
  tail -n 40 "$sanitize_log"
  echo "sanitizer build failed; see $sanitize_log"
  failed=$((failed + 1))
fi

[ "$skipped" -gt 0 ] && echo "($skipped tests skipped: see the logs for why, usually ../shared/data being absent)"
echo "tests: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
