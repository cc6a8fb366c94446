#!/usr/bin/env bash
# The README's demo: installs what it needs, builds, and runs bvhtok on a real clip shipped in data/.
# Usage (as root on Debian 12): bash scripts/demo.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh > /dev/null
bvhtok=build/cli/bvhtok
clip=data/takes/trn/bvh/demo_000.bvh
mkdir -p out/demo
echo "== bvhtok info $clip"
$bvhtok info --summary "$clip"
echo
echo "== bvhtok convert: 20 fps, upper body (trinity-upper), with 6D features"
$bvhtok convert "$clip" -o out/demo/demo_000_upper.bvh --fps 20 --joints trinity-upper \
  --features out/demo/demo_000_upper.npy --root-position
$bvhtok info --summary out/demo/demo_000_upper.bvh
echo
echo "== the same clip at 30 fps (slerp), full body"
$bvhtok convert "$clip" -o out/demo/demo_000_30fps.bvh --fps 30
$bvhtok info --summary out/demo/demo_000_30fps.bvh | grep -E "frames|frame time"
echo
echo "== bvhtok clean: one take with its transcript, the spans a dataset keeps and drops"
$bvhtok clean "$clip" --transcript data/takes/trn/tsv/demo_000.tsv -o out/demo/demo_000_clean.bvh --joints trinity-upper
echo
echo "== bvhtok dataset build: the sample takes in data/takes (motion + espeak-ng speech + transcripts)"
$bvhtok dataset build data/takes -o out/demo/dataset --joints trinity-upper --force
echo
$bvhtok dataset info out/demo/dataset
echo
echo "Wrote: out/demo/demo_000_upper.bvh (BVH), out/demo/demo_000_upper.npy (frames x 15 x 6 float32),"
echo "       out/demo/demo_000_upper.root.npy (frames x 3), out/demo/demo_000_30fps.bvh, out/demo/demo_000_clean.bvh,"
echo "       out/demo/dataset/ (windows.npy, audio.npy, word_ids.npy, mean.npy, std.npy, vocab.json, index.json)"
