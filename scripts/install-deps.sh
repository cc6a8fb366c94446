#!/usr/bin/env bash
# Installs every Debian package bvhtok needs to build, test, fuzz and benchmark (libtorch-dev for the
# built-in codecs and prior; libdnnl-dev for the codecs' inference pass on oneDNN; python3-torch only
# for the benches' PyTorch references; python3-pandas for the bench that runs PyMO; libjs-three, three.js, built into `bvhtok view`'s pages; chromium for
# the tests that play those pages and exported glTF files headless; ffmpeg (ffprobe) for the tests that open
# the videos; gltf-validator, from npm into /opt/bvhtok-test-tools, for the tests that open exported glTF
# files the way users do). Idempotent: run it as often as you like.
# Usage: sudo scripts/install-deps.sh        (as root on Debian 12 "bookworm" or newer)
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libglm-dev libyaml-cpp-dev doctest-dev libcli11-dev
  libopenblas0-pthread
  libsndfile1-dev libsoxr-dev nlohmann-json3-dev zlib1g-dev
  libstb-dev libgif-dev libtinygltf-dev libassimp-dev
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri
  libjs-three
  clang libclang-rt-dev
  libtorch-dev libgloo-dev libdnnl-dev
  python3-numpy python3-torch python3-pandas
  chromium ffmpeg
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js and npm for the glTF-Validator: Debian's packages unless a Node.js with npm is already there.
command -v npm >/dev/null 2>&1 || missing+=(nodejs npm)
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
else
  echo "install-deps: installing ${#missing[@]} of ${#packages[@]} packages (with their dependencies): ${missing[*]}"
  $SUDO apt-get -o DPkg::Lock::Timeout=300 update -qq
  $SUDO apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends "${missing[@]}"
fi

# The Khronos glTF-Validator (test-only), pinned, where tests/CMakeLists.txt looks for it.
validator=2.0.0-dev.3.10
tools=/opt/bvhtok-test-tools
if ! grep -q "\"version\": \"$validator\"" "$tools/node_modules/gltf-validator/package.json" 2>/dev/null; then
  echo "install-deps: installing gltf-validator $validator (npm) into $tools"
  $SUDO mkdir -p "$tools"
  $SUDO npm install --prefix "$tools" --no-audit --no-fund --loglevel=error "gltf-validator@$validator"
fi
echo "install-deps: done"
