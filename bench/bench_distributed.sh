#!/usr/bin/env bash
# Data-parallel codec training over c10d/Gloo on this machine: steps/s, samples/s and the all-reduce
# time per step for 1 and 2 local ranks of the paper-size VQ-VAE (the default config: W = 256, batch 32),
# one compute thread per rank. Usage: bench/bench_distributed.sh BVHTOK [STEPS] [WIDTH]
# (cmake --build build --target bench_distributed runs it with the build's bvhtok).
set -euo pipefail
bvhtok=${1:?usage: bench_distributed.sh BVHTOK [STEPS] [WIDTH]}
steps=${2:-60}
width=${3:-256}
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bvhtok" dataset build "$here/data/takes" -o "$work/ds" --joints trinity-upper > /dev/null
printf 'network: {width: %s}\n' "$width" > "$work/config.yaml"
echo "codec train, vqvae W = $width, batch 32 (whole batch), $steps steps, 1 thread per rank"
printf '%-6s %9s %10s %16s %12s\n' ranks steps/s samples/s "all-reduce/step" "comm share"
for ranks in 1 2; do
  line=$("$bvhtok" codec train --dataset "$work/ds" --codec vqvae --config "$work/config.yaml" --threads 1 \
           --steps "$steps" --checkpoint-every 0 --nproc "$ranks" -o "$work/m$ranks.model" 2>&1 | grep "step $steps/$steps")
  rate=$(sed -E 's/.* ([0-9.]+) steps\/s.*/\1/' <<< "$line")
  comm=$(grep -oE 'all-reduce [0-9.]+ s' <<< "$line" | grep -oE '[0-9.]+' || echo 0)
  awk -v r="$ranks" -v rate="$rate" -v comm="$comm" -v steps="$steps" 'BEGIN {
    per = comm / steps * 1000; share = (rate > 0) ? comm / (steps / rate) * 100 : 0;
    printf "%-6s %9.2f %10.1f %13.1f ms %11.0f%%\n", r, rate, rate * 32, per, share }'
done
bytes=$(stat -c %s "$work/m1.model")
echo "model file $bytes bytes (about $((bytes / 4)) float32 parameters and buffers: the gradient all-reduced each step)"
