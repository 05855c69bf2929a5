#!/usr/bin/env bash
# Installs every build and runtime dependency from Debian 12's archive, and three.js (for the
# 3D view of report.html) from the npm registry into .web/ (ignored by git).
# Idempotent: when everything is present it prints nothing and exits 0.
# Usage: scripts/install-deps.sh [--training] [--tests]   (needs root or sudo)
#   --training  also Debian's PyTorch, NumPy and OpenCV for Python, which only
#               scripts/train-hair-network.py needs (the toolkit itself runs without them);
#   --tests     everything the tests use: --training's packages (the training program is
#               tested), Debian's Blender (the add-on's test) and Chromium with playwright-core
#               from npm (the report's browser test). scripts/test.sh asks for it.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)

packages=(
  cmake g++ make pkg-config
  libflann-dev liblz4-dev libembree-dev libopenvdb-dev libboost-iostreams-dev
  libhdf5-dev libopenmesh-dev libcgal-dev libopencv-dev libopencv-contrib-dev libceres-dev
  libeigen3-dev libtbb-dev libcli11-dev nlohmann-json3-dev libfmt-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev colmap libsqlite3-dev libdlib-dev libdlib-data ffmpeg
  clang-14 libclang-rt-14-dev python3
)
# npm packages, pinned: three.js's last release with a classic-script build (build/three.min.js,
# which a page opened from file:// can load; browsers refuse ES modules there), and the browser
# driver of the report's test.
web_packages=(three@0.149.0)
tests=0
for option in "$@"; do
  case "$option" in
    --training) packages+=(python3-torch python3-numpy python3-opencv python3-onnx) ;;
    --tests) tests=1; packages+=(python3-torch python3-numpy python3-opencv python3-onnx blender chromium); web_packages+=(playwright-core@1.64.1) ;;
    *) echo "install-deps: unknown option $option (usage: scripts/install-deps.sh [--training] [--tests])" >&2; exit 2 ;;
  esac
done
command -v npm >/dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# The npm packages that .web/ lacks (their folder is the check).
install_web() {
  local wanted=() p
  for p in "${web_packages[@]}"; do
    [ -f "$root/.web/node_modules/${p%@*}/package.json" ] || wanted+=("$p")
  done
  [ ${#wanted[@]} -eq 0 ] && return 0
  echo "install-deps: npm install ${wanted[*]} (into .web/)"
  mkdir -p "$root/.web"
  if ! npm install --prefix "$root/.web" --no-audit --no-fund --silent "${wanted[@]}" >"$root/.web/npm.log" 2>&1; then
    tail -n 20 "$root/.web/npm.log" >&2
    if [ $tests -eq 1 ]; then
      echo "install-deps: npm could not install ${wanted[*]} (see .web/npm.log); the tests need them" >&2
      return 1
    fi
    echo "install-deps: warning: npm could not install ${wanted[*]}: report.html will have no 3D view" >&2
  fi
}

if [ ${#missing[@]} -eq 0 ]; then
  install_web
  exit
fi

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
echo "install-deps: installing ${#missing[@]} package(s): ${missing[*]}"
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
install_web
