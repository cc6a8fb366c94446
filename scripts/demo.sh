#!/usr/bin/env bash
# The README's demo: installs what it needs, builds, and runs bvhtok on a real clip shipped in data/.
# Usage (as root on Debian 12): bash scripts/demo.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh > /dev/null
bvhtok=build/cli/bvhtok
clip=data/trinity/rand_21.bvh
mkdir -p out/demo
echo "== bvhtok info $clip"
$bvhtok info --summary "$clip"
echo
echo "== bvhtok convert: 20 fps, upper body (trinity-upper), with 6D features"
$bvhtok convert "$clip" -o out/demo/rand_21_upper.bvh --fps 20 --joints trinity-upper \
  --features out/demo/rand_21_upper.npy --root-position
$bvhtok info --summary out/demo/rand_21_upper.bvh
echo
echo "== the same clip at 30 fps (slerp), full body"
$bvhtok convert "$clip" -o out/demo/rand_21_30fps.bvh --fps 30
$bvhtok info --summary out/demo/rand_21_30fps.bvh | grep -E "frames|frame time"
echo
echo "Wrote: out/demo/rand_21_upper.bvh (BVH), out/demo/rand_21_upper.npy (frames x 15 x 6 float32),"
echo "       out/demo/rand_21_upper.root.npy (frames x 3), out/demo/rand_21_30fps.bvh"
