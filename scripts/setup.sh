#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine for bvhtok: installs every package the build needs (idempotent) and builds
# the Release configuration in build/. Extra arguments go to cmake.
# Usage (as root): bash scripts/setup.sh [-DOPTION=VALUE ...]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh build "$@"
