#!/usr/bin/env bash
# bench_gltf_blender.sh: is bvhtok's GLB what Blender sees? Exports a clip with `bench_export
# --blender-check` (clip.glb plus bvhtok's FK positions in expected.json) into a temporary folder,
# imports it with Blender's own glTF importer (bench/blender_gltf_check.py) and compares every bone's
# world position at 4 frames. Prints Blender's version and the check's result lines; exits with the
# check's status (0: within 1e-4 m and >= 95 % of the nodes matched by name).
# Installs Debian's blender with apt-get when it is missing (needs root; bench-only, not a build need).
#
#   bash bench/bench_gltf_blender.sh [CLIP.bvh]    (from the repository root; default data/takes/trn/bvh/demo_000.bvh)
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
clip="${1:-$repo_root/data/takes/trn/bvh/demo_000.bvh}"
[[ -f "$clip" ]] || { echo "bench_gltf_blender: no such clip: $clip" >&2; exit 2; }

if ! command -v blender >/dev/null 2>&1; then
  if [[ $(id -u) -ne 0 ]]; then
    echo "bench_gltf_blender: blender is missing; install it as root (apt-get install --no-install-recommends blender)" >&2
    exit 2
  fi
  echo "bench_gltf_blender: installing Debian's blender (bench-only)..." >&2
  DEBIAN_FRONTEND=noninteractive apt-get update -q >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends blender >&2
fi

cmake --build "$repo_root/build" --target bench_export -j2 >&2

check_dir="$(mktemp -d /tmp/bvhtok-gltf-blender-XXXXXX)"
trap 'rm -rf "$check_dir"' EXIT

"$repo_root/build/bench/bench_export" --blender-check "$check_dir" --clip "$clip"

blender --version 2>/dev/null | head -n 1
status=0
blender -b --factory-startup --python-exit-code 1 -P "$repo_root/bench/blender_gltf_check.py" -- \
  "$check_dir/clip.glb" "$check_dir/expected.json" >"$check_dir/blender.log" 2>&1 || status=$?
grep -E '^(blender_gltf_|Error|Traceback)|Error:' "$check_dir/blender.log" || true
if [[ $status -ne 0 ]] && ! grep -q '^blender_gltf_check=' "$check_dir/blender.log"; then
  echo "bench_gltf_blender: Blender failed before the check finished (exit $status); its last lines:" >&2
  tail -n 20 "$check_dir/blender.log" >&2
fi
exit "$status"
