#!/usr/bin/env bash
# bench_video_blender.sh: `bvhtok video` against Blender 3.4 rendering the same clip the way GENEA's visualiser
# does (Workbench, MATCAP, 1280x720, 30 fps, H.264 with the speech; bench/blender_video_render.py), per frame,
# on this machine in one run. Builds bench_video, runs it with --seconds S (S = 10, or enough for FRAMES) and
# --write-clip, which times bvhtok's write_video of an S s synthetic clip (83 joints, synthetic speech-like
# audio) and writes that clip and audio; then Blender renders frames 1..FRAMES of that BVH with that WAV
# (headless: Blender falls back to surfaceless EGL on Mesa by itself). Prints both per-frame times, the load
# averages, and `video_speed_ratio=<Blender s per frame / bvhtok s per frame>` (goal: at least 20); exits 1
# when the ratio is under 20, 2 or Blender's status when something failed. Blender's per-frame time is its
# render call's wall time over FRAMES (blender_seconds_per_frame); the median time between finished frames
# (steady state, without the render's start-up) and the CPU-time ratio (all threads of each process; less
# sensitive to other work on a busy machine) are printed too, for comparison.
#
#   bash bench/bench_video_blender.sh [FRAMES]    (from the repository root; default 60)
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
frames="${1:-60}"
[[ "$frames" =~ ^[1-9][0-9]*$ ]] || { echo "usage: bash bench/bench_video_blender.sh [FRAMES]" >&2; exit 2; }
seconds=$(( frames > 300 ? (frames + 29) / 30 : 10 ))
command -v blender >/dev/null 2>&1 || { echo "bench_video_blender: blender is missing (apt-get install blender)" >&2; exit 2; }

cmake --build "$repo_root/build" --target bench_video -j2 >&2

work="$(mktemp -d /tmp/bvhtok-video-blender-XXXXXX)"
trap 'rm -rf "$work"' EXIT

load() { cut -d' ' -f1 /proc/loadavg; }
value() { sed -n "s/^$1=//p" "$2" | tail -n 1; }

echo "bench_video_blender: bvhtok: bench_video --seconds $seconds (load average $(load))" >&2
status=0
"$repo_root/build/bench/bench_video" --seconds "$seconds" --write-clip "$work" >"$work/bvhtok.log" || status=$?
cat "$work/bvhtok.log"
bvhtok_per_frame="$(value video_seconds_per_frame "$work/bvhtok.log")"
if [[ -z "$bvhtok_per_frame" ]]; then
  echo "bench_video_blender: bench_video failed (exit $status)" >&2
  exit 2
fi

blender --version 2>/dev/null | head -n 1
blender_load_before="$(load)"
echo "bench_video_blender: Blender: $frames frames (load average $blender_load_before)" >&2
status=0
blender -b --factory-startup --python-exit-code 1 -P "$repo_root/bench/blender_video_render.py" -- \
  "$work/clip.bvh" "$work/clip.wav" "$work/blender.mp4" "$frames" >"$work/blender.log" 2>&1 || status=$?
blender_load_after="$(load)"
grep -E '^(blender_|Error|Traceback)|Error:' "$work/blender.log" || true
blender_per_frame="$(value blender_seconds_per_frame "$work/blender.log")"
blender_steady="$(value blender_steady_seconds_per_frame "$work/blender.log")"
blender_cpu="$(value blender_cpu_seconds_per_frame "$work/blender.log")"
if [[ $status -ne 0 || -z "$blender_per_frame" ]]; then
  echo "bench_video_blender: Blender failed (exit $status); its last lines:" >&2
  tail -n 20 "$work/blender.log" >&2
  exit $(( status == 0 ? 2 : status ))
fi

echo
echo "# bvhtok vs Blender, per 1280x720 frame"
python3 - "$bvhtok_per_frame" "$blender_per_frame" "$blender_steady" "$frames" "$seconds" \
  "$(value video_cpu_seconds "$work/bvhtok.log")" "$blender_cpu" \
  "$(value load_average_before "$work/bvhtok.log")" "$(value load_average_after "$work/bvhtok.log")" \
  "$blender_load_before" "$blender_load_after" <<'EOF'
import sys
(bvhtok, blender, steady, frames, seconds, bvhtok_cpu_total, blender_cpu,
 bvhtok_load_before, bvhtok_load_after, blender_load_before, blender_load_after) = sys.argv[1:]
bvhtok, blender, steady, blender_cpu = float(bvhtok), float(blender), float(steady), float(blender_cpu)
bvhtok_frames = int(seconds) * 30
bvhtok_cpu = float(bvhtok_cpu_total) / bvhtok_frames
print("bvhtok_seconds_per_frame=%.6g   (write_video, %s s = %d frames, load average %s -> %s)"
      % (bvhtok, seconds, bvhtok_frames, bvhtok_load_before, bvhtok_load_after))
print("blender_seconds_per_frame=%.6g   (render call over %s frames, load average %s -> %s)"
      % (blender, frames, blender_load_before, blender_load_after))
print("blender_steady_seconds_per_frame=%.6g   (median between finished frames; ratio %.3g)" % (steady, steady / bvhtok))
print("bvhtok_cpu_seconds_per_frame=%.6g   blender_cpu_seconds_per_frame=%.6g   (all threads; CPU ratio %.3g)"
      % (bvhtok_cpu, blender_cpu, blender_cpu / bvhtok_cpu))
ratio = blender / bvhtok
print("video_speed_ratio=%.6g" % ratio)
print("video_speed_ratio_target=>=20")
print("video_speed_ratio_status=%s" % ("PASS" if ratio >= 20 else "FAIL"))
sys.exit(0 if ratio >= 20 else 1)
EOF
