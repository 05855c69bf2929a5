#!/usr/bin/env bash
# Installs every build and runtime dependency from Debian 12's archive.
# Idempotent: when everything is present it prints nothing and exits 0.
# Usage: scripts/install-deps.sh [--training]   (needs root or sudo)
#   --training  also Debian's PyTorch, NumPy and OpenCV for Python, which only
#               scripts/train-hair-network.py needs (the toolkit itself runs without them);
#               scripts/test.sh asks for them, to test the training program.
set -euo pipefail

packages=(
  cmake g++ make pkg-config
  libflann-dev liblz4-dev libembree-dev libopenvdb-dev libboost-iostreams-dev
  libhdf5-dev libopenmesh-dev libcgal-dev libopencv-dev libopencv-contrib-dev libceres-dev
  libeigen3-dev libtbb-dev libcli11-dev nlohmann-json3-dev libfmt-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev colmap libsqlite3-dev libdlib-dev libdlib-data ffmpeg
  clang-14 libclang-rt-14-dev python3
)
if [ "${1:-}" = "--training" ]; then
  packages+=(python3-torch python3-numpy python3-opencv)
elif [ -n "${1:-}" ]; then
  echo "install-deps: unknown option $1 (usage: scripts/install-deps.sh [--training])" >&2
  exit 2
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
echo "install-deps: installing ${#missing[@]} package(s): ${missing[*]}"
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
