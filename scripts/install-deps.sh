#!/usr/bin/env bash
# Installs every Debian package bvhtok needs to build, test, fuzz and benchmark (libtorch-dev for the
# built-in codecs and prior; libdnnl-dev for the codecs' inference pass on oneDNN; python3-torch only
# for the benches' PyTorch references; chromium for the test that plays `bvhtok view`'s HTML player
# headless). Idempotent: run it as often as you like.
# Usage: sudo scripts/install-deps.sh        (as root on Debian 12 "bookworm" or newer)
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libglm-dev libyaml-cpp-dev doctest-dev libcli11-dev
  libopenblas0-pthread
  libsndfile1-dev libsoxr-dev nlohmann-json3-dev zlib1g-dev
  libstb-dev libgif-dev
  clang libclang-rt-dev
  libtorch-dev libgloo-dev libdnnl-dev
  python3-numpy python3-torch
  chromium
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
echo "install-deps: installing ${#missing[@]} of ${#packages[@]} packages (with their dependencies): ${missing[*]}"
$SUDO apt-get -o DPkg::Lock::Timeout=300 update -qq
$SUDO apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
