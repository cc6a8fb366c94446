#!/usr/bin/env bash
# Interrupted runs (data-spec/outputs.md): SIGINT/SIGTERM remove the run's temporaries and end it by the
# signal (exit 128 + N); the temporaries of a killed run (SIGKILL) are removed by the next run, with a note.
#
#   tests/hostile/interrupt_test.sh BVHTOK REPO_ROOT [--no-torch]
#
# Cases: a dataset build stopped by SIGINT and by SIGTERM while its OUT.tmp-PID-* folder exists; a
# dataset build killed by SIGKILL, then built again (the stale folder is removed, with a note); a stale
# file temporary beside a convert output; with torch, codec training stopped by SIGINT while it writes
# checkpoints every step (no .ckpt.tmp-* left). Exit status 1 if any case failed.
set -u
# Job control: a non-interactive shell starts background jobs with SIGINT ignored (and bvhtok, like every
# program, keeps an ignored SIGINT ignored); with -m they get the signals a user's Ctrl-C or kill sends.
set -m
[ $# -ge 2 ] || { echo "usage: $0 BVHTOK REPO_ROOT [--no-torch]" >&2; exit 2; }
BVHTOK=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
ROOT=$(cd "$2" && pwd)
NO_TORCH=0
[ "${3:-}" = "--no-torch" ] && NO_TORCH=1
W=$(mktemp -d "${TMPDIR:-/tmp}/bvhtok-interrupt.XXXXXX") || exit 2
trap 'rm -rf "$W"' EXIT
failed=0
pass() { echo "ok   $1"; }
fail() { echo "FAIL $1: $2"; failed=1; }

# Many takes, so that a build lasts long enough to be interrupted: the demo takes copied 40 times.
mkdir -p "$W/takes"
for i in $(seq -w 1 40); do
  for f in "$ROOT"/data/takes/trn/bvh/*.bvh; do
    stem=$(basename "$f" .bvh)
    cp "$f" "$W/takes/${stem}_$i.bvh"
    cp "$ROOT/data/takes/trn/tsv/$stem.tsv" "$W/takes/${stem}_$i.tsv"
    cp "$ROOT/data/takes/trn/wav/$stem.wav" "$W/takes/${stem}_$i.wav"
  done
done

# wait_for GLOB SECONDS: true once something matches GLOB.
wait_for() {
  local deadline=$((SECONDS + $2))
  while [ $SECONDS -lt $deadline ]; do
    compgen -G "$1" >/dev/null && return 0
    sleep 0.02
  done
  return 1
}

interrupt_build() {  # interrupt_build SIGNAL EXPECTED_CODE
  local out="$W/ds_$1" pid code
  "$BVHTOK" dataset build "$W/takes" -o "$out" --joints trinity-upper --jobs 1 >"$W/log" 2>&1 &
  pid=$!
  if ! wait_for "$out.tmp-*" 60; then kill -9 $pid 2>/dev/null; fail "build_$1" "no $out.tmp-* appeared"; return; fi
  kill "-$1" $pid
  wait $pid
  code=$?
  if [ $code -ne "$2" ]; then fail "build_$1" "exit $code, expected $2 ($(tail -2 "$W/log"))"
  elif compgen -G "$out*" >/dev/null; then fail "build_$1" "left $(ls -d "$out"*)"
  else pass "build_$1: stopped by $1 (exit $code), no temporary left"; fi
}
interrupt_build INT 130
interrupt_build TERM 143

# SIGKILL leaves the temporary; the next build removes it and says so.
out="$W/ds_kill"
"$BVHTOK" dataset build "$W/takes" -o "$out" --joints trinity-upper --jobs 1 >"$W/log" 2>&1 &
pid=$!
if wait_for "$out.tmp-*" 60; then
  kill -9 $pid
  wait $pid 2>/dev/null
  stale=$(ls -d "$out".tmp-* 2>/dev/null | head -1)
  if [ -z "$stale" ]; then fail build_kill "SIGKILL left no temporary to clean (the test needs one)"
  else
    "$BVHTOK" dataset build "$ROOT/data/takes" -o "$out" --joints trinity-upper >"$W/log" 2>&1
    code=$?
    if [ $code -ne 0 ]; then fail build_kill "rebuild exit $code"
    elif [ -e "$stale" ]; then fail build_kill "the stale $stale is still there"
    elif ! grep -q "note: removed $stale" "$W/log"; then fail build_kill "no note about $stale: $(head -3 "$W/log")"
    elif [ ! -f "$out/index.json" ]; then fail build_kill "the rebuilt dataset is missing"
    else pass "build_kill: the next build removed $(basename "$stale") with a note"; fi
  fi
else
  kill -9 $pid 2>/dev/null; fail build_kill "no $out.tmp-* appeared"
fi

# A stale file temporary (its PID is no process) beside an output.
mkdir -p "$W/conv"
stale="$W/conv/.o.bvh.tmp-2147483646-AbCdEf"
echo half > "$stale"
"$BVHTOK" convert "$ROOT/data/takes/trn/bvh/demo_000.bvh" -o "$W/conv/o.bvh" >"$W/log" 2>&1
code=$?
if [ $code -ne 0 ] || [ -e "$stale" ] || ! grep -q "note: removed" "$W/log"; then
  fail convert_stale "exit $code, stale present: $([ -e "$stale" ] && echo yes || echo no), log: $(head -2 "$W/log")"
else pass "convert_stale: removed with a note"; fi

if [ $NO_TORCH -eq 1 ]; then
  echo "left out 1 case: codec training needs torch (--no-torch)"
else
  "$BVHTOK" dataset build "$ROOT/data/takes" -o "$W/ds" --joints trinity-upper >/dev/null 2>&1
  "$BVHTOK" codec train --dataset "$W/ds" --codec vqvae -o "$W/m.model" --steps 100000 --checkpoint-every 1 \
    --threads 1 >"$W/log" 2>&1 &
  pid=$!
  if wait_for "$W/m.model.ckpt" 120; then
    sleep 1
    kill -INT $pid
    wait $pid
    code=$?
    if [ $code -ne 130 ]; then fail train_int "exit $code, expected 130 ($(tail -1 "$W/log"))"
    elif compgen -G "$W/.m.model*tmp-*" >/dev/null; then fail train_int "left $(ls "$W"/.m.model*tmp-*)"
    elif [ -e "$W/m.model" ]; then fail train_int "a model was written by an interrupted run"
    else pass "train_int: stopped by SIGINT (exit 130), the last checkpoint kept, no temporary left"; fi
  else
    kill -9 $pid 2>/dev/null; fail train_int "no checkpoint appeared ($(tail -2 "$W/log"))"
  fi
fi
exit $failed
