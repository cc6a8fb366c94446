#!/usr/bin/env bash
# The README's demo: installs what it needs, builds, and runs bvhtok on a real clip shipped in data/.
# Usage (as root on Debian 12): bash scripts/demo.sh
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== set-up: installing Debian packages and building bvhtok (the first run takes about 10-15 minutes; later runs seconds)"
# Condensed: install-deps' own lines, dpkg's "Setting up" and the build's progress; errors (stderr) pass unfiltered,
# and on a failure the whole output is printed (e.g. a failed cmake configure, which build.sh prints on stdout).
setup_log=$(mktemp)
trap 'rm -f "$setup_log"' EXIT
if ! bash scripts/setup.sh | tee "$setup_log" \
    | { grep --line-buffered -E '^(install-deps|Setting up|\[ *[0-9]+%\] (Building|Linking))' || true; }; then
  echo "set-up failed; its whole output:" >&2
  cat "$setup_log" >&2
  exit 1
fi
echo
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
echo "== bvhtok codec train: a small VQ-VAE (data/configs/demo-vqvae.yaml) on the sample dataset, about 30 s"
$bvhtok codec train --dataset out/demo/dataset --codec vqvae --config data/configs/demo-vqvae.yaml \
  --steps 1000 --seed 1 -o out/demo/demo.model
echo
echo "== bvhtok tokenize / decode: the training take to 16 indices per window and back to BVH"
$bvhtok tokenize "$clip" --model out/demo/demo.model -o out/demo/demo_000.tokens
$bvhtok decode out/demo/demo_000.tokens --model out/demo/demo.model -o out/demo/demo_000_decoded.bvh
$bvhtok decode out/demo/demo_000.tokens --model out/demo/demo.model -o out/demo/demo_000_decoded_full.bvh \
  --template "$clip"
echo
echo "== bvhtok codec eval: mean geodesic angle (degrees) and root-aligned FK position error (cm) over the 15 joints"
echo "training take (demo_000):"
$bvhtok codec eval --model out/demo/demo.model --dataset out/demo/dataset --split trn | grep -E "^(joint|mean|codes)"
echo "held-out take (demo_001: other motion; a codec trained on one 10 s take cannot generalise to it):"
$bvhtok codec eval --model out/demo/demo.model --dataset out/demo/dataset --split val --json out/demo/eval.json \
  | grep -E "^(joint|mean|codes)"
echo
echo "== bvhtok render: the original take and its reconstruction side by side, as stick figures"
$bvhtok render "$clip" out/demo/demo_000_decoded_full.bvh -o out/demo/original_vs_decoded.png --poses 4
$bvhtok render "$clip" out/demo/demo_000_decoded_full.bvh -o out/demo/original_vs_decoded.gif --size 240x240
echo
echo "== bvhtok prior train: a small GPT prior (data/configs/demo-prior.yaml) over the codec's tokens, about a minute"
$bvhtok prior train --dataset out/demo/dataset --codec out/demo/demo.model --config data/configs/demo-prior.yaml \
  --steps 400 --seed 1 -o out/demo/demo.prior
echo
echo "== bvhtok generate: gestures for the held-out speech (data/takes/val: espeak-ng audio and its transcript)"
speech=data/takes/val/wav/demo_001.wav
words=data/takes/val/tsv/demo_001.tsv
$bvhtok generate --codec out/demo/demo.model --prior out/demo/demo.prior --audio $speech --transcript $words \
  --samples 2 --seed 1 -o out/demo/generated.bvh
$bvhtok generate --codec out/demo/demo.model --prior out/demo/demo.prior --audio $speech --transcript $words \
  --seed 1 --stitch paper -o out/demo/generated_paper.bvh
$bvhtok generate --codec out/demo/demo.model --prior out/demo/demo.prior --audio $speech --transcript $words \
  --seed 1 -o out/demo/generated_full.bvh --template "$clip"
echo
echo "== bvhtok eval: jerk around the window seams / elsewhere (paper stitching jumps, blend does not)"
echo "paper (seams every 54 frames from 64):"
$bvhtok eval out/demo/generated_paper.bvh --seam-every 54 --seam-first 64 | tail -1
echo "blend (24-frame cross-fades start every 40 frames from 40):"
$bvhtok eval out/demo/generated_1.bvh --seam-every 40 --seam-first 40 | tail -1
echo
echo "== bvhtok eval train-fgd, eval --fgd: Frechet Gesture Distance of the generated takes against the real motion"
echo "(an extractor trained on the two shipped takes only: a demonstration, not a benchmark)"
$bvhtok eval train-fgd data/takes --joints trinity-upper --chunks 30 --steps 300 -o out/demo/demo.fgd 2>&1 | tail -1
$bvhtok eval out/demo/generated_1.bvh out/demo/generated_2.bvh out/demo/demo_000_decoded.bvh --reference data/takes \
  --fgd out/demo/demo.fgd --json out/demo/fgd.json 2>/dev/null | grep -E "^(file|out/|FGD)"
echo
echo "== bvhtok render: the two generated takes for the same speech, side by side"
$bvhtok render out/demo/generated_1.bvh out/demo/generated_2.bvh -o out/demo/generated.gif --size 240x240
echo
echo "== bvhtok view: the same two takes in a 3D web player with the held-out speech and captions (one HTML file)"
$bvhtok view out/demo/generated_1.bvh out/demo/generated_2.bvh --audio $speech --transcript $words -o out/demo/generated.html
echo
echo "== bvhtok video: the two generated takes side by side with the held-out speech (MP4: H.264 + AAC)"
$bvhtok video out/demo/generated_1.bvh out/demo/generated_2.bvh --audio $speech --transcript $words -o out/demo/generated.mp4 \
  --camera upper
echo
echo "== bvhtok export: the generated gestures (full skeleton) on the mannequin, as glTF for engines"
$bvhtok export out/demo/generated_full.bvh -o out/demo/generated.glb
echo "Open out/demo/generated.glb in Blender (File > Import > glTF 2.0, then play the timeline), Unity (a glTF"
echo "importer such as glTFast), Unreal (File > Import) or three.js (GLTFLoader + AnimationMixer)."
echo
echo "Look at out/demo/original_vs_decoded.png (4 poses, original left, decoded right), the animation"
echo "out/demo/original_vs_decoded.gif, and out/demo/generated.gif (gestures generated from speech alone); open"
echo "out/demo/generated.html in a browser to play them with their speech (orbit camera, scrubber, captions), or"
echo "watch out/demo/generated.mp4."
echo
echo "Wrote: out/demo/demo_000_upper.bvh (BVH), out/demo/demo_000_upper.npy (frames x 15 x 6 float32),"
echo "       out/demo/demo_000_upper.root.npy (frames x 3), out/demo/demo_000_30fps.bvh, out/demo/demo_000_clean.bvh,"
echo "       out/demo/dataset/ (windows.npy, audio.npy, word_ids.npy, mean.npy, std.npy, vocab.json, index.json),"
echo "       out/demo/demo.model (+ .ckpt), out/demo/demo_000.tokens, out/demo/demo_000_decoded.bvh (15 joints),"
echo "       out/demo/demo_000_decoded_full.bvh (the full 57-joint skeleton), out/demo/eval.json,"
echo "       out/demo/demo.prior (+ .ckpt), out/demo/generated_1.bvh and _2.bvh (two takes for the same speech),"
echo "       out/demo/generated_paper.bvh, out/demo/generated_full.bvh (full skeleton), out/demo/generated.gif,"
echo "       out/demo/generated.html, out/demo/generated.glb (glTF), out/demo/generated.mp4, out/demo/demo.fgd (FGD extractor), out/demo/fgd.json"
