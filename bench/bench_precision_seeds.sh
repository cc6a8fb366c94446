#!/usr/bin/env bash
# bf16 against float32 training on the tokenizers issue's held-out protocol (issue 20: held-out error
# within 3 % of float32's), over many seeds. One seed's held-out error lies up to 12 % from its
# precision's mean (7 held-out windows), so one pair of runs cannot tell 3 % apart: this runs
# `bench_codec_quality --steps 2200 --codecs vqvae --seed S --precision P` for every seed in
# [FIRST, LAST] and both precisions, then prints each precision's mean and standard deviation, and
# bf16's difference from float32 in %: of the means, and paired (seed by seed) with its 95 % interval.
# Usage: bash bench/bench_precision_seeds.sh [FIRST] [LAST] [OUT_DIR] [BUILD_DIR] [BF16_TRAINING]
#   (defaults 0 29, the repository's bench-precision-seeds/ and build/; about 3.6-4.2 min per seed on
#   2 cores, both precisions)
#   BF16_TRAINING: YAML of the codec config's `training` section for the bf16 runs only, e.g.
#   '{stochastic_rounding: true}' (use another OUT_DIR for each: its results are kept by name).
#   Results are kept in OUT_DIR as fp32.S.txt and bf16.S.txt: a second call skips the seeds it has,
#   so an interrupted run resumes, and LAST can be raised later.
set -euo pipefail
first=${1:-0}
last=${2:-29}
if ! [[ $first =~ ^[0-9]+$ && $last =~ ^[0-9]+$ ]] || ((first >= last)); then
  echo "bench_precision_seeds.sh: FIRST and LAST must be seeds (whole numbers) with FIRST < LAST, not '$first' '$last'" >&2
  exit 2
fi
# OUT_DIR and BUILD_DIR are taken from the caller's directory; the clips from the repository's.
out=$(realpath -m "${3:-$(dirname "$0")/../bench-precision-seeds}")
quality=$(realpath -m "${4:-$(dirname "$0")/../build}")/bench/bench_codec_quality
bf16_training=${5:-}
cd "$(dirname "$0")/.."
clips=(../shared/data/naogestures_trinity/rand_21.bvh ../shared/data/naogestures_trinity/sampled_3_temp100_0k_2.bvh
       ../shared/data/gesticulator_demo/gen_motion.bvh)
mkdir -p "$out"
for seed in $(seq "$first" "$last"); do
  for precision in fp32 bf16; do
    result=$out/$precision.$seed.txt
    if [[ -e $result ]]; then
      grep -q '^all_targets_pass=' "$result" && continue
      echo "bench_precision_seeds.sh: $result exists but is not a bench_codec_quality result; not replacing it" >&2
      exit 1
    fi
    echo "seed $seed, $precision ..." >&2
    config=()  # bench_codec_quality's --config replaces the codec's: vqvae's |V| = 128 is repeated
    if [[ $precision == bf16 && -n $bf16_training ]]; then config=(--config "vq: {codebook_size: 128}
training: $bf16_training"); fi
    if ! "$quality" --steps 2200 --codecs vqvae --seed "$seed" --precision "$precision" "${config[@]}" "${clips[@]}" > "$result.partial" 2>&1; then
      echo "bench_precision_seeds.sh: seed $seed, $precision failed; its output is in $result.partial" >&2
      exit 1
    fi
    mv "$result.partial" "$result"
  done
done
python3 - "$out" "$first" "$last" "$bf16_training" <<'EOF'
import math, statistics, sys
out, first, last, bf16_training = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
keys = [('vqvae_heldout_degrees', 'held-out deg'), ('vqvae_heldout_cm', 'held-out cm'),
        ('vqvae_train_degrees', 'training deg'), ('vqvae_train_cm', 'training cm')]
def facts(path):
    return dict(line.strip().split('=', 1) for line in open(path) if '=' in line and not line.startswith(' '))
def t975(df):  # Student's t two-sided 95 % quantile (Cornish-Fisher, two terms): within 0.01 from 9 seeds on
    z = 1.959964
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)
runs = {p: [facts(f'{out}/{p}.{s}.txt') for s in range(first, last + 1)] for p in ('fp32', 'bf16')}
n = last - first + 1
print(f'seeds {first}-{last} ({n} per precision), 2200 steps, vqvae, W = 256' +
      (f'; bf16 with training: {bf16_training}' if bf16_training else ''))
print("paired: the mean over seeds of bf16 / fp32 - 1 at the same seed (the same initial weights and batches;")
print("        one seed's two runs are correlated, so this is the sharper comparison)")
for key, name in keys:
    a = [float(r[key]) for r in runs['fp32']]
    b = [float(r[key]) for r in runs['bf16']]
    ma, mb = statistics.mean(a), statistics.mean(b)
    ratios = [100 * (y / x - 1) for x, y in zip(a, b)]
    paired, half = statistics.mean(ratios), t975(n - 1) * statistics.stdev(ratios) / math.sqrt(n)
    print(f'{name:13s} fp32 {ma:.3f} (sd {statistics.stdev(a):.3f})  bf16 {mb:.3f} (sd {statistics.stdev(b):.3f})  '
          f'means {100 * (mb / ma - 1):+.1f} %  paired {paired:+.1f} % (95 %: {paired - half:+.1f} to {paired + half:+.1f} %; '
          f'bf16 higher at {sum(r > 0 for r in ratios)} of {n} seeds)')
EOF
