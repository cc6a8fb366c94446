#!/usr/bin/env bash
# Fuzzes the BVH reader (and the writer, FK and joint subsets on what it accepts) with libFuzzer.
#
# Usage:
#   scripts/fuzz.sh [SECONDS]          build, seed a fresh corpus, fuzz for SECONDS (default 60)
#   scripts/fuzz.sh --repro FILE...    build, then run the harness once on each FILE (a saved crash)
#
# Needs clang++ with libFuzzer (Debian: clang libclang-rt-dev; see scripts/install-deps.sh), Eigen
# and yaml-cpp. No CMake: the harness tests/fuzz/fuzz_bvh_reader.cpp and skeleton/src/*.cpp are
# compiled in one clang++ call with -fsanitize=fuzzer,address,undefined (UB aborts too).
# Everything it writes goes to build-fuzz/:
#   fuzz_bvh_reader   the harness (rebuilt when a source is newer, or always with FUZZ_REBUILD=1)
#   corpus/           created fresh each run from tests/fuzz/seeds/ and the small *.bvh files
#                     (<= 4096 bytes) under data/ and tests/corpus/ (tests/corpus/fuzz-crashes/ excluded)
#   artifacts/        crash-*, leak-*, timeout-*, oom-* inputs libFuzzer saves
#   fuzz.log          libFuzzer's full output
# Environment: CXX (default clang++), FUZZ_REBUILD=1, FUZZ_ARGS (extra libFuzzer flags).
# Last line on success: "fuzz: N executions in S s, no crash". When libFuzzer finds a crash, leak,
# timeout or OOM the script prints the saved input(s) and exits with libFuzzer's exit code; keep a
# reproducer by copying it to tests/corpus/fuzz-crashes/ and check it with --repro.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

CXX="${CXX:-clang++}"
out=build-fuzz
bin="$out/fuzz_bvh_reader"
harness=tests/fuzz/fuzz_bvh_reader.cpp
mkdir -p "$out"

# --- build -------------------------------------------------------------------------------------
needs_build=0
if [ "${FUZZ_REBUILD:-0}" = 1 ] || [ ! -x "$bin" ]; then
  needs_build=1
elif [ -n "$(find "$harness" skeleton/src skeleton/include -newer "$bin" -print -quit)" ]; then
  needs_build=1
fi
if [ "$needs_build" = 1 ]; then
  echo "fuzz: building $bin"
  build_start=$(date +%s.%N)
  "$CXX" -std=c++17 -O1 -g -fno-omit-frame-pointer \
    -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
    -I skeleton/include -I /usr/include/eigen3 \
    "$harness" skeleton/src/*.cpp -lyaml-cpp -o "$bin.tmp"
  mv "$bin.tmp" "$bin"
  build_end=$(date +%s.%N)
  echo "fuzz: build took $(awk -v a="$build_start" -v b="$build_end" 'BEGIN { printf "%.1f", b - a }') s"
else
  echo "fuzz: $bin is up to date (FUZZ_REBUILD=1 forces a build)"
fi

export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

# --- reproduce -----------------------------------------------------------------------------------
if [ "${1:-}" = "--repro" ]; then
  shift
  [ "$#" -gt 0 ] || { echo "fuzz: --repro needs at least one input file" >&2; exit 2; }
  exec "$bin" "$@"
fi

seconds="${1:-60}"
case "$seconds" in
  '' | *[!0-9]*) echo "fuzz: SECONDS must be a whole number, got '$seconds' (see the usage at the top of $0)" >&2; exit 2 ;;
esac

# --- corpus --------------------------------------------------------------------------------------
corpus="$out/corpus"
artifacts="$out/artifacts"
rm -rf "$corpus"
mkdir -p "$corpus" "$artifacts"
seeds=0
for dir in tests/fuzz/seeds data tests/corpus; do
  [ -d "$dir" ] || continue
  while IFS= read -r -d '' f; do
    # Flatten paths into unique names: data/a/b.bvh -> data__a__b.bvh
    cp "$f" "$corpus/$(printf '%s' "$f" | sed 's#/#__#g')"
    seeds=$((seeds + 1))
  done < <(find "$dir" -path tests/corpus/fuzz-crashes -prune -o -type f -name '*.bvh' -size -4097c -print0)
done
echo "fuzz: $seeds seed file(s) in $corpus"

dict_args=()
[ -f tests/fuzz/bvh.dict ] && dict_args=(-dict=tests/fuzz/bvh.dict)

# --- fuzz ----------------------------------------------------------------------------------------
log="$out/fuzz.log"
# Artifacts are told apart by file time, so note the newest one before the run.
marker="$out/.run-start"
touch "$marker"
echo "fuzz: running for $seconds s (log: $log)"
fuzz_start=$(date +%s.%N)
rc=0
# shellcheck disable=SC2086  # FUZZ_ARGS is a list of flags on purpose
"$bin" "$corpus" ${dict_args[@]+"${dict_args[@]}"} \
  -max_total_time="$seconds" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
  -print_final_stats=1 -artifact_prefix="$artifacts/" ${FUZZ_ARGS:-} 2>&1 | tee "$log" || rc=$?
fuzz_end=$(date +%s.%N)
elapsed=$(awk -v a="$fuzz_start" -v b="$fuzz_end" 'BEGIN { printf "%.0f", b - a }')

execs=$(sed -n 's/^stat::number_of_executed_units: *\([0-9][0-9]*\).*/\1/p' "$log" | tail -n 1)
execs="${execs:-unknown}"

if [ "$rc" -ne 0 ]; then
  echo "fuzz: libFuzzer exited with code $rc after $execs executions in $elapsed s" >&2
  found=$(find "$artifacts" -type f -newer "$marker" | sort)
  if [ -n "$found" ]; then
    echo "fuzz: saved input(s) (replay with: scripts/fuzz.sh --repro FILE):" >&2
    while IFS= read -r f; do echo "  $f"; done <<<"$found" >&2
  fi
  rm -f "$marker"
  exit "$rc"
fi
rm -f "$marker"
echo "fuzz: $execs executions in $elapsed s, no crash"
