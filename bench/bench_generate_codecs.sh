#!/usr/bin/env bash
# Generation speed per built-in codec, as a user runs `bvhtok generate`: default-size codecs (vqvae,
# rvq, parts) and default priors on the demo takes (trained 2 steps each: speed does not depend on the
# weights), then 3 runs of `generate` on the demo's 19 s of speech each, printing "x real time".
# Usage: bash bench/bench_generate_codecs.sh [BUILD_DIR]    (default build; a Release build with torch)
set -euo pipefail
cd "$(dirname "$0")/.."
bvhtok=${1:-build}/cli/bvhtok
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bvhtok" dataset build data/takes -o "$work/ds" --joints trinity-upper > /dev/null
wav=data/takes/val/wav/demo_001.wav
for codec in vqvae rvq parts; do
  "$bvhtok" codec train --dataset "$work/ds" --codec "$codec" --steps 2 --checkpoint-every 0 -o "$work/$codec.model" > /dev/null 2>&1
  "$bvhtok" prior train --dataset "$work/ds" --codec "$work/$codec.model" --steps 2 --checkpoint-every 0 -o "$work/$codec.prior" > /dev/null 2>&1
  for run in 1 2 3; do
    speed=$("$bvhtok" generate --codec "$work/$codec.model" --prior "$work/$codec.prior" --audio "$wav" --seed "$run" \
            -o "$work/$codec.bvh" 2>&1 | grep -o '[0-9.]*x real time')
    echo "$codec run $run: $speed (goal: at least 50x)"
  done
done
