#!/usr/bin/env bash
# The GPT prior's three ways of predicting several token streams (transformer.streams: depth,
# parallel, interleaved; data-spec/prior-config.md), side by side on body-part tokens: a `parts`
# codec (arms-torso, vqvae inside) trained on the demo takes, then one prior per mode with the same
# seed and steps, each reporting its last training loss, the validation NLL (nats per token) and
# top-1 accuracy on the demo's held-out take, its training time per step, and `bvhtok generate`'s
# speed on the held-out take's 19 s of speech (3 runs, "x real time").
# Usage: bash bench/bench_prior_streams.sh [BUILD_DIR]    (default build; a Release build with torch)
#   CODEC_STEPS (default 400) and PRIOR_STEPS (default 400) set the training lengths. The demo's one
#   training take is small: the priors overfit it, so the best validation NLL (every 50 steps) is given
#   beside the last.
set -euo pipefail
cd "$(dirname "$0")/.."
bvhtok=${1:-build}/cli/bvhtok
codec_steps=${CODEC_STEPS:-400}
prior_steps=${PRIOR_STEPS:-400}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bvhtok" dataset build data/takes -o "$work/ds" --joints trinity-upper > /dev/null
wav=data/takes/val/wav/demo_001.wav
"$bvhtok" codec train --dataset "$work/ds" --codec parts --steps "$codec_steps" --checkpoint-every 0 -o "$work/parts.model" \
  > /dev/null 2>&1
# One step first, so that the dataset is tokenized (and cached) before any mode is timed.
"$bvhtok" prior train --dataset "$work/ds" --codec "$work/parts.model" --steps 1 --checkpoint-every 0 -o "$work/warm.prior" \
  > /dev/null 2>&1
echo "codec: parts (arms-torso, vqvae inside), $codec_steps steps per part; priors: $prior_steps steps, seed 0"
for mode in depth parallel interleaved; do
  printf 'transformer: {streams: %s}\ntraining: {validate_every: 50}\n' "$mode" > "$work/$mode.yaml"
  start=$(date +%s.%N)
  "$bvhtok" prior train --dataset "$work/ds" --codec "$work/parts.model" --config "$work/$mode.yaml" \
    --steps "$prior_steps" --checkpoint-every 0 -o "$work/$mode.prior" > "$work/$mode.out" 2> "$work/$mode.err"
  seconds=$(echo "$(date +%s.%N) - $start" | bc -l)
  progress=$(tr '\r' '\n' < "$work/$mode.err" | grep 'val nll')
  last=$(echo "$progress" | tail -1)
  best=$(echo "$progress" | sed 's/.*val nll \([0-9.]*\)  val top-1 \([0-9.]*\).*/\1 \2/' | sort -n | head -1)
  printf '%-11s last: %s, %s, %s; best val nll %s (top-1 %s); %.1f ms per step (with start-up)\n' "$mode:" \
    "$(echo "$last" | grep -o 'loss [0-9.]*' | head -1)" "$(echo "$last" | grep -o 'val nll [0-9.]*')" \
    "$(echo "$last" | grep -o 'val top-1 [0-9.]*')" ${best} "$(echo "1000 * $seconds / $prior_steps" | bc -l)"
  for run in 1 2 3; do
    speed=$("$bvhtok" generate --codec "$work/parts.model" --prior "$work/$mode.prior" --audio "$wav" --seed "$run" \
            -o "$work/$mode.bvh" 2>&1 | grep -o '[0-9.]*x real time')
    echo "  generate run $run: $speed"
  done
done
