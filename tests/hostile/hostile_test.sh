#!/usr/bin/env bash
# Hostile-values test suite for every bvhtok command.
#
#   tests/hostile/hostile_test.sh BVHTOK REPO_ROOT [--no-torch]
#
# Every case runs one bvhtok command (in a private scratch folder, under `timeout`) and checks ALL of:
#   1. the exit code is the expected one (0 ok, 1 invalid/missing input, 2 bad command line,
#      3 an output could not be written or is refused);
#   2. no signal death (code < 128), no "terminate called" / "*Sanitizer" / "runtime error:" on stderr;
#   3. a failing command prints an error line (`error: ...` or `file:line:col: error: ...`) and at most
#      MAXLINES (default 5) lines on stderr;
#   4. no temporary (*.tmp-*, *.partial, *.old-*) is left anywhere in the scratch folder;
#   5. every input (everything under the scratch's in/ folder: BVH, WAV, TSV, models, folders of takes,
#      plugins) is byte-identical afterwards, and no file or folder appeared in or vanished from in/.
# One line per case (ok / FAIL / skip), a summary, and exit status 1 if any case failed.
#
# --no-torch leaves out the cases that need a model or prior (tokenize, decode, generate, codec/prior train,
# codec eval, eval --fgd, eval train-fgd); the summary says how many and why.
#
# SAFETY: nothing here ever names a path under /dev as an output. Device outputs use a private node
# (mknod SCRATCH/sp/null c 1 3), FIFO outputs a private mkfifo with a reader.
#
# The case table is at the end: one line per case
#   t ID EXPECTED 'OPTIONS' bvhtok-arguments...
# EXPECTED: an exit code, or several allowed ones as "0|1". OPTIONS: '-' or comma-separated tokens:
#   torch          needs a model/prior (left out with --no-torch)
#   plugin         needs the test plugin library (left out when it is not built)
#   has:TEXT       stderr must contain TEXT (fixed string)
#   limit          stderr must explain a limit (limit / too large / too many / at most / exceed / maximum)
#   json:FILE      FILE must exist and parse as strict UTF-8 JSON (python3)
#   utf8:FILE      FILE must exist and be valid UTF-8 (python3)
#   exists:PATH    PATH must exist afterwards (e.g. a dataset built from the good takes)
#   absent:PATH    PATH must not exist afterwards
#   chardev        creates sp/null (c 1 3) before; it must still be a char device afterwards
#   fifo           creates sp/fifo with a reader before; afterwards still a FIFO, the reader got bytes
#   symlink        creates sp/L.bvh -> ../in/T.bvh and sp/L.png -> ../in/T.bvh; still symlinks afterwards
#   tmo:N          time limit N seconds instead of 120 (a hit is a failure)
#   maxl:N         allow N stderr lines instead of 5 (progress lines of builds and training)
#   env:VAR=VALUE  run with this environment variable
# Comments "JUDGEMENT" mark expected codes that are a design choice, for the engineer to adjust.
set -u

if [ $# -lt 2 ]; then
  echo "usage: $0 BVHTOK REPO_ROOT [--no-torch]" >&2
  exit 2
fi
BVHTOK=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
ROOT=$(cd "$2" && pwd)
NO_TORCH=0
[ "${3:-}" = "--no-torch" ] && NO_TORCH=1

for _ in 1 2 3 4 5 6 7 8 9 10 11 12; do [ -x "$BVHTOK" ] && break; sleep 5; done
if [ ! -x "$BVHTOK" ]; then echo "error: $BVHTOK is not an executable" >&2; exit 2; fi

HAVE_PY=0
command -v python3 >/dev/null 2>&1 && HAVE_PY=1

W=$(mktemp -d "${TMPDIR:-/tmp}/bvhtok-hostile.XXXXXX") || exit 2
READER_PID=
cleanup() {
  if [ -n "$READER_PID" ]; then kill -KILL "$READER_PID" 2>/dev/null; fi
  rm -rf "$W"
}
trap cleanup EXIT
cd "$W" || exit 2
mkdir in out sp

# ---------------------------------------------------------------------------------------------- inputs
TAKES=$ROOT/data/takes
COMPAT=$ROOT/tests/data/compat
cp "$TAKES/trn/bvh/demo_000.bvh" in/T.bvh
printf 'glTF\002\000\000\000junk' > in/noise.glb
printf 'Kaydara FBX Binary  \000\032\000junk' > in/noise.fbx
printf '<?xml version="1.0"?><COLLADA version="1.4.1"><library_nodes>' > in/noise.dae
cp "$ROOT/tests/corpus/fuzz-crashes/character-oom-dae-2.4GB-allocation" in/oom.dae  # assimp asks for 2.4 GB
"$BVHTOK" export in/T.bvh -o in/full.glb > /dev/null && head -c 5000 in/full.glb > in/trunc.glb && rm in/full.glb
cp "$TAKES/trn/tsv/demo_000.tsv" in/T.tsv
cp "$TAKES/trn/wav/demo_000.wav" in/T.wav
cp "$TAKES/val/bvh/demo_001.bvh" in/V.bvh
cp -r "$TAKES" in/takes
cp "$COMPAT/demo.model" in/M.model
cp "$COMPAT/demo.prior" in/P.prior
cp "$COMPAT/demo.fgd" in/F.fgd
cp "$COMPAT/demo_000.tokens" in/TOK.tokens
echo "a regular file, not a dataset" > in/F.txt
mkdir in/adir.bvh in/adir.tokens
printf 'x\n' > in/adir.bvh/keep

# Frame Time variants (line "Frame Time: 0.050000" of demo_000.bvh)
for ft in 1e6:1e6 5e-324:denorm 0:0 -1:neg nan:nan inf:inf 1000:max 0.00001:min; do
  sed "s/^Frame Time: .*/Frame Time: ${ft%%:*}/" in/T.bvh > "in/ft_${ft##*:}.bvh"
done
FTLINE=$(grep -n '^Frame Time:' in/T.bvh | cut -d: -f1)

# Truncated BVH files
size=$(stat -c %s in/T.bvh)
head -c $((size * 3 / 4)) in/T.bvh > in/trunc.bvh            # cut in the middle of a MOTION row
motion_line=$(grep -n '^MOTION' in/T.bvh | cut -d: -f1)
head -n $((motion_line - 1)) in/T.bvh > in/nomotion.bvh       # hierarchy only, no MOTION section
head -n 100 in/T.bvh > in/midhier.bvh                         # cut inside the hierarchy
: > in/empty.bvh
head -c 2000 /dev/urandom > in/binary.bvh                      # (reading /dev/urandom as an INPUT only)

# Non-UTF-8: a Latin-1 file name, a joint name and a transcript word with byte 0xE9
CAFE=in/caf$'\xe9'.bvh
cp in/T.bvh "$CAFE"
sed 's/^\(\s*\)JOINT Spine1\s*$/\1JOINT Spin\xe91/' in/T.bvh > in/J.bvh
printf '0.300\t0.865\tcaf\xe9\n0.945\t1.338\twith\n1.418\t1.851\tyour\n1.931\t2.450\thands\n' > in/L1.tsv
cp -r "$TAKES" in/takes_l1
printf '0.300\t0.865\tcaf\xe9\n0.945\t1.338\twith\n1.418\t1.851\tyour\n1.931\t2.450\thands\n7.050\t7.360\tis\n' \
  > in/takes_l1/trn/tsv/demo_000.tsv

# TextGrid transcripts (data-spec/textgrid.md): the demo words, short format, a Latin-1 word; the same
# as UTF-16LE; truncated; a count no file can hold; a binary TextGrid; a folder of takes using one.
textgrid_short() {  # TSV on stdin -> a short-format TextGrid with one interval tier "words"
  awk -F'\t' 'BEGIN { n = 0 } { s[n] = $1; e[n] = $2; w[n] = $3; n++ }
    END { printf "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n%s\n<exists>\n1\n", e[n-1];
          printf "\"IntervalTier\"\n\"words\"\n0\n%s\n%d\n", e[n-1], n;
          for (i = 0; i < n; i++) printf "%s\n%s\n\"%s\"\n", s[i], e[i], w[i] }'
}
textgrid_short < in/L1.tsv > in/L1.TextGrid
{ printf '\xff\xfe'; iconv -f LATIN1 -t UTF-16LE in/L1.TextGrid; } > in/U16.TextGrid
head -c 120 in/L1.TextGrid > in/trunc.TextGrid
printf 'File type = "ooTextFile"\nObject class = "TextGrid"\n0 1 <exists> 1 "IntervalTier" "words" 0 1 4611686018427387904\n0 1 "a"\n' \
  > in/huge.TextGrid
printf 'ooBinaryFile\x08TextGrid\x00\x00\x00\x00' > in/bin.TextGrid
cp -r "$TAKES" in/takes_tg
textgrid_short < "$TAKES/trn/tsv/demo_000.tsv" > in/takes_tg/trn/tsv/demo_000.TextGrid
textgrid_short < in/L1.tsv > in/takes_tg/val/tsv/demo_001.TextGrid
rm in/takes_tg/trn/tsv/demo_000.tsv in/takes_tg/val/tsv/demo_001.tsv

# Motion capture without speech: a folder of BVH files; a clip of another skeleton (GENEA's rest pose, 5 frames)
mkdir -p in/mocap && cp in/T.bvh in/mocap/a.bvh && cp in/T.bvh in/mocap/b.bvh
# The same skeleton with its LeftArm pointing down (another rest pose): one dataset refuses the two
mkdir -p in/two_rigs && cp in/T.bvh in/two_rigs/a.bvh
awk '/JOINT LeftArm/ { print; getline; print; getline; print "OFFSET 0 -18.4158 0"; next } { print }' in/T.bvh > in/two_rigs/b.bvh
awk '/^Frames:/ { print "Frames: 5"; next } { print } /^Frame Time:/ { getline row; for (i = 0; i < 5; i++) print row; exit }' \
  "$ROOT/../shared/data/genea2022_skeleton/genea2022_baseline_pipe_skeleton_restpose_1frame.bvh" > in/genea.bvh

# Folders of takes with one broken take (demo_002, a copy of demo_000) among the good ones
make_bad_takes() {  # NAME -> in/NAME with trn/*/demo_002.*
  cp -r "$TAKES" "in/$1"
  cp "$TAKES/trn/bvh/demo_000.bvh" "in/$1/trn/bvh/demo_002.bvh"
  cp "$TAKES/trn/tsv/demo_000.tsv" "in/$1/trn/tsv/demo_002.tsv"
  cp "$TAKES/trn/wav/demo_000.wav" "in/$1/trn/wav/demo_002.wav"
  printf 'demo_002,finger_incl,1\n' >> "in/$1/trn/metadata.csv"
}
make_bad_takes takes_ft1e6;  cp in/ft_1e6.bvh    in/takes_ft1e6/trn/bvh/demo_002.bvh
make_bad_takes takes_denorm; cp in/ft_denorm.bvh in/takes_denorm/trn/bvh/demo_002.bvh
make_bad_takes takes_ftnan;  cp in/ft_nan.bvh    in/takes_ftnan/trn/bvh/demo_002.bvh
make_bad_takes takes_trunc;  cp in/trunc.bvh     in/takes_trunc/trn/bvh/demo_002.bvh

# WAV files (crafted with printf: little-endian header fields)
le32() { local v=$1; printf "\\x$(printf %02x $((v & 255)))\\x$(printf %02x $(((v >> 8) & 255)))\\x$(printf %02x $(((v >> 16) & 255)))\\x$(printf %02x $(((v >> 24) & 255)))"; }
le16() { local v=$1; printf "\\x$(printf %02x $((v & 255)))\\x$(printf %02x $(((v >> 8) & 255)))"; }
wav_header() {  # RATE BITS FORMAT DATA_BYTES
  local rate=$1 bits=$2 fmt=$3 n=$4 ba=$(($2 / 8))
  printf 'RIFF'; le32 $((36 + n)); printf 'WAVEfmt '; le32 16; le16 "$fmt"; le16 1
  le32 "$rate"; le32 $((rate * ba)); le16 "$ba"; le16 "$bits"; printf 'data'; le32 "$n"
}
{ wav_header 1 16 1 158400; head -c 158400 /dev/zero; } > in/slow.wav         # 79200 samples at 1 Hz: 22 h
# float WAV, every other sample NaN (0x7fc00000), the others 0.1 (0x3dcccccd); 1 s at 16 kHz
{ wav_header 16000 32 3 64000; for _ in $(seq 8000); do printf '\xcd\xcc\xcc\x3d\x00\x00\xc0\x7f'; done; } > in/nan.wav
{ wav_header 16000 32 3 64000; for _ in $(seq 16000); do printf '\x00\x00\x80\x7f'; done; } > in/inf.wav
head -c 30 in/T.wav > in/trunc.wav
{ wav_header 0 16 1 3200; head -c 3200 /dev/zero; } > in/rate0.wav

# Token files (one JSON line: {"codec":...,"frames":200,...,"tokens":[[5,1,32,...],...],...})
for v in 2147483648:2p31 1e30:1e30 1.5:frac 9223372036854775808:2p63 -1:neg; do
  sed "s/\"tokens\":\[\[5,/\"tokens\":[[${v%%:*},/" in/TOK.tokens > "in/tok_${v##*:}.tokens"
done
sed 's/"frames":200,/"frames":2147483647,/' in/TOK.tokens > in/tok_frames.tokens
sed 's/"fps":20\.0,/"fps":30.0,/' in/TOK.tokens > in/tok_fps30.tokens
# two windows, the second one ending at frame 2147483647: a clip of 2^31 frames
sed -e 's/"frames":200,/"frames":2147483647,/' \
    -e 's/"start_frames":\[[^]]*\]/"start_frames":[0,2147483583]/' \
    -e 's/"tokens":\[\(\[[^]]*\]\),\(\[[^]]*\]\),.*\]\],"tokens_per_window"/"tokens":[\1,\2],"tokens_per_window"/' \
    in/TOK.tokens > in/tok_huge.tokens
head -c 300 in/TOK.tokens > in/tok_trunc.tokens
: > in/tok_empty.tokens

# YAML configs
printf 'training:\n  learning_rate: .inf\n' > in/lr_inf.yaml
printf 'training:\n  learning_rate: .nan\n' > in/lr_nan.yaml
printf 'training:\n  learning_rate: -.inf\n' > in/lr_ninf.yaml
printf 'network:\n  width: 1000000000\n' > in/codec_wide.yaml
printf 'transformer:\n  width: 1000000000\n' > in/prior_wide.yaml
printf 'training:\n  batch_size: 1e30\n' > in/codec_batch.yaml

# Plugins (the test plugins of the build tree, if built)
PLUGIN_SRC=
for p in "$(dirname "$BVHTOK")/../tests/libtest_kmeans_plugin.so" "$ROOT/build/tests/libtest_kmeans_plugin.so"; do
  if [ -f "$p" ]; then PLUGIN_SRC=$p; break; fi
done
if [ -n "$PLUGIN_SRC" ]; then
  cp "$PLUGIN_SRC" in/A.so
  cp "$PLUGIN_SRC" in/B.so
  head -c $(($(stat -c %s "$PLUGIN_SRC") / 2)) "$PLUGIN_SRC" > in/half.so
  mkdir in/plugdir in/plugdir_two
  cp "$PLUGIN_SRC" in/plugdir_two/one.so
  cp "$PLUGIN_SRC" in/plugdir_two/two.so
  cp in/half.so in/plugdir/half.so
fi
echo "just text" > in/text.so
mkdir in/dir.so

# Features of the demo take (input of from-features)
"$BVHTOK" convert in/T.bvh -o in/T20.bvh --fps 20 --features in/T20.npy >/dev/null 2>&1 ||
  echo "note: setting up in/T20.npy failed (the from-features cases will fail)"
# A valid folder of takes inside the output folder of ds_around
mkdir in/outer && cp -r "$TAKES" in/outer/takes

# A dataset built from the demo takes (input of codec train / prior train / codec eval)
if ! "$BVHTOK" dataset build in/takes -o in/DS --joints trinity-upper >setup.log 2>&1; then
  echo "note: setting up the dataset in/DS failed (cases that train on it will fail): $(head -c 300 setup.log)"
fi
rm -f setup.log

LONG=$(head -c 100000 /dev/zero | tr '\0' 'a')
LONGDIR=out/$(head -c 200 /dev/zero | tr '\0' 'd')/$(head -c 300 /dev/zero | tr '\0' 'e')
DIGITS=$(head -c 400 /dev/zero | tr '\0' '9')

cp -a in pristine

# ------------------------------------------------------------------------------------------ machinery
snapshot() {
  (cd "$W/in" && find . -type f -print0 | sort -z | xargs -0 sha256sum
   find . \( -type d -o -type l -o -type p -o -type c \) -printf '%y %p %l\n' | sort)
}
BASE_SNAPSHOT=$(snapshot)

n_ok=0; n_fail=0; n_skip=0
declare -a FAILED=()
declare -A SKIP_REASONS=()
reasons=()

chk_has() { grep -qF -- "$1" "$W/stderr" || reasons+=("stderr lacks '$1'"); }
chk_limit() {
  grep -qiE 'limit|too (large|big|many|long)|at most|exceed|maximum' "$W/stderr" ||
    reasons+=("stderr does not explain a limit")
}
chk_json() {
  [ "$HAVE_PY" = 1 ] || return 0
  if [ ! -f "$1" ]; then reasons+=("$1 was not written"); return; fi
  python3 -c 'import json,sys; json.load(open(sys.argv[1], encoding="utf-8", errors="strict"))' "$1" 2>/dev/null ||
    reasons+=("$1 is not valid UTF-8 JSON")
}
chk_utf8() {
  [ "$HAVE_PY" = 1 ] || return 0
  if [ ! -f "$1" ]; then reasons+=("$1 was not written"); return; fi
  python3 -c 'import sys; open(sys.argv[1], "rb").read().decode("utf-8")' "$1" 2>/dev/null ||
    reasons+=("$1 is not valid UTF-8")
}
chk_exists() { [ -e "$1" ] || reasons+=("$1 does not exist"); }
chk_absent() { [ ! -e "$1" ] || reasons+=("$1 exists"); }
pre_chardev() { mknod sp/null c 1 3 2>/dev/null || { skip_this="cannot mknod a char device (not root?)"; }; }
chk_chardev() { [ -c sp/null ] || reasons+=("sp/null is no longer a char device ($(stat -c %F sp/null 2>&1))"); }
pre_fifo() {
  [ -n "$skip_this" ] && return  # a skipped case starts no reader (one killed before its exec could block forever)
  mkfifo sp/fifo || { skip_this="cannot mkfifo"; return; }
  cat sp/fifo > sp/captured &
  READER_PID=$!
}
chk_fifo() {
  [ -p sp/fifo ] || reasons+=("sp/fifo is no longer a FIFO ($(stat -c %F sp/fifo 2>&1))")
  local i
  for i in 1 2 3 4 5 6 7 8 9 10; do kill -0 "$READER_PID" 2>/dev/null || break; sleep 0.2; done
  if kill -0 "$READER_PID" 2>/dev/null; then
    kill -KILL "$READER_PID" 2>/dev/null  # SIGKILL: a TERM caught before cat's exec would leave it blocked in open()
    reasons+=("the FIFO's reader never got an end of file")
  fi
  wait "$READER_PID" 2>/dev/null
  READER_PID=
  [ -s sp/captured ] || reasons+=("the FIFO's reader got no bytes")
}
pre_symlink() { ln -s ../in/T.bvh sp/L.bvh; ln -s ../in/T.bvh sp/L.png; }
chk_symlink() { [ -L sp/L.bvh ] && [ -L sp/L.png ] || reasons+=("a symlink output was replaced by a file"); }
pre_tmo() { tmo=$1; }
pre_maxl() { maxl=$1; }
pre_env() { case_env+=("$1"); }
pre_torch() { [ "$NO_TORCH" = 1 ] && skip_this="needs a model or prior (--no-torch)"; }
pre_plugin() { [ -n "$PLUGIN_SRC" ] || skip_this="the test plugin libtest_kmeans_plugin.so is not built"; }

# t ID EXPECTED OPTIONS ARGS...
t() {
  local id=$1 expected=$2 opts=$3; shift 3
  local tmo=120 maxl=5 skip_this= tok name arg
  local -a case_env=() toks=()
  reasons=()
  rm -rf out sp; mkdir out sp
  [ "$opts" != "-" ] && IFS=',' read -r -a toks <<< "$opts"
  for tok in "${toks[@]}"; do
    name=${tok%%:*}; arg=; [ "$name" != "$tok" ] && arg=${tok#*:}
    if declare -F "pre_$name" >/dev/null; then "pre_$name" "$arg"; fi
  done
  local shown
  shown=$(printf '%q ' "$@")
  if [ -n "$skip_this" ]; then
    n_skip=$((n_skip + 1))
    SKIP_REASONS[$skip_this]=$(( ${SKIP_REASONS[$skip_this]:-0} + 1 ))
    echo "skip $id: bvhtok $shown($skip_this)"
    if [ -n "$READER_PID" ]; then kill -KILL "$READER_PID" 2>/dev/null; wait "$READER_PID" 2>/dev/null; READER_PID=; fi
    return
  fi
  local start end rc
  start=$(date +%s)
  env "${case_env[@]}" timeout -k 5 "$tmo" "$BVHTOK" "$@" > "$W/stdout" 2> "$W/stderr" < /dev/null
  rc=$?
  end=$(date +%s)

  # 1. exit code / 2. signals and crashes
  if [ "$rc" = 124 ] || [ "$rc" = 137 ]; then
    reasons+=("timed out after ${tmo} s")
  elif [ "$rc" -ge 128 ]; then
    reasons+=("killed by signal $((rc - 128)) (exit $rc)")
  elif ! [[ "|$expected|" == *"|$rc|"* ]]; then
    reasons+=("exit $rc, expected $expected")
  fi
  if grep -qE 'terminate called|Sanitizer|runtime error:' "$W/stderr"; then
    reasons+=("crash report on stderr: $(grep -m1 -E 'terminate called|Sanitizer|runtime error:' "$W/stderr" | head -c 160)")
  fi
  # 3. the error message
  if [ "$rc" != 0 ] && [ "$rc" -lt 124 ]; then
    grep -qE '^error:|: error:' "$W/stderr" ||
      reasons+=("no 'error:' line on stderr: '$(head -n 1 "$W/stderr" | head -c 160)'")
    local lines
    lines=$(grep -c . "$W/stderr")
    [ "$lines" -le "$maxl" ] || reasons+=("$lines lines on stderr (at most $maxl)")
  fi
  # option checks
  for tok in "${toks[@]}"; do
    name=${tok%%:*}; arg=; [ "$name" != "$tok" ] && arg=${tok#*:}
    if declare -F "chk_$name" >/dev/null; then "chk_$name" "$arg"; fi
  done
  # 4. temporaries
  local temps
  temps=$(find "$W" \( -name '*.tmp-*' -o -name '*.partial' -o -name '*.old-*' \) -printf '%P\n' 2>/dev/null | head -n 5)
  if [ -n "$temps" ]; then
    reasons+=("temporaries left: $(echo $temps)")
    find "$W" -mindepth 1 -maxdepth 1 \( -name '*.tmp-*' -o -name '*.partial' -o -name '*.old-*' \) -exec rm -rf {} +
  fi
  # 5. inputs unchanged
  local now
  now=$(snapshot)
  if [ "$now" != "$BASE_SNAPSHOT" ]; then
    local changed
    changed=$(diff <(echo "$BASE_SNAPSHOT") <(echo "$now") | awk '/^[<>]/ {print $3}' | sort -u | head -n 4)
    reasons+=("input changed: $(echo $changed)")
    rm -rf in; cp -a pristine in
  fi
  [ -c /dev/null ] || echo "!!! /dev/null is no longer a char device: this suite never writes to it; something else did"

  if [ ${#reasons[@]} = 0 ]; then
    n_ok=$((n_ok + 1))
    echo "ok   $id: bvhtok $shown(exit $rc, $((end - start)) s)"
  else
    n_fail=$((n_fail + 1))
    local r joined=
    for r in "${reasons[@]}"; do joined+="${joined:+; }$r"; done
    FAILED+=("$id")
    echo "FAIL $id: bvhtok $shown-- $joined"
  fi
}

# ------------------------------------------------------------------------------------------ the cases
U=trinity-upper

# --- Frame Time: a BVH whose Frame Time is huge, denormal, 0, negative, nan or inf
# JUDGEMENT: 1e6 s per frame is outside the supported frame times (base/limits.hpp: 10 us .. 1000 s): refused
# when read, naming file:line (1), by every command (resampling it to 20 fps would make 4e9 frames).
# The largest and smallest frame times read fine; resampling the largest to 20 fps would need 4 million
# frames of every channel, past the 2^27 values of a clip: refused before allocating (it once took 20 GB).
t ftmax_info       0 - info in/ft_max.bvh
t ftmax_convert    1 limit convert in/ft_max.bvh -o out/o.bvh --fps 20
t ftmax_clean      1 limit clean in/ft_max.bvh -o out/o.bvh --joints $U
t ftmax_eval       0 - eval in/ft_max.bvh
t ftmin_convert    0 - convert in/ft_min.bvh -o out/o.bvh --fps 20
t ftmin_eval       0 - eval in/ft_min.bvh
t ft1e6_info      1 has:ft_1e6.bvh:$FTLINE info in/ft_1e6.bvh
t ft1e6_convert   1 has:ft_1e6.bvh:$FTLINE convert in/ft_1e6.bvh -o out/o.bvh --fps 20
t ft1e6_clean     1 has:ft_1e6.bvh:$FTLINE clean in/ft_1e6.bvh -o out/o.bvh --joints $U
t ft1e6_eval      1 has:ft_1e6.bvh:$FTLINE eval in/ft_1e6.bvh
t ft1e6_render    1 has:ft_1e6.bvh:$FTLINE render in/ft_1e6.bvh -o out/o.png
# JUDGEMENT: 5e-324 s per frame is a rate of 1/5e-324 = inf fps: refused when read, naming file:line (1).
t ftdenorm_info    1 has:ft_denorm.bvh:$FTLINE info in/ft_denorm.bvh
t ftdenorm_convert 1 has:ft_denorm.bvh:$FTLINE convert in/ft_denorm.bvh -o out/o.bvh --fps 20
t ftdenorm_clean   1 has:ft_denorm.bvh:$FTLINE clean in/ft_denorm.bvh -o out/o.bvh --joints $U
t ftdenorm_eval    1 has:ft_denorm.bvh:$FTLINE eval in/ft_denorm.bvh
t ftdenorm_render  1 has:ft_denorm.bvh:$FTLINE render in/ft_denorm.bvh -o out/o.png
for v in 0 neg nan inf; do
  t ft${v}_info    1 has:ft_$v.bvh:$FTLINE info in/ft_$v.bvh
  t ft${v}_convert 1 has:ft_$v.bvh:$FTLINE convert in/ft_$v.bvh -o out/o.bvh --fps 20
  t ft${v}_clean   1 has:ft_$v.bvh:$FTLINE clean in/ft_$v.bvh -o out/o.bvh --joints $U
  t ft${v}_eval    1 has:ft_$v.bvh:$FTLINE eval in/ft_$v.bvh
  t ft${v}_render  1 has:ft_$v.bvh:$FTLINE render in/ft_$v.bvh -o out/o.png
done

# --- bad flag values (2)
t conv_fps_1e7    2 - convert in/T.bvh -o out/o.bvh --fps 1e7      # JUDGEMENT: a rate with no sane use: refused
t conv_fps_1e308  2 - convert in/T.bvh -o out/o.bvh --fps 1e308
t conv_fps_nan    2 - convert in/T.bvh -o out/o.bvh --fps nan
t conv_fps_inf    2 - convert in/T.bvh -o out/o.bvh --fps inf
t conv_fps_neg    2 - convert in/T.bvh -o out/o.bvh --fps -5
t conv_fps_0      2 - convert in/T.bvh -o out/o.bvh --fps 0
t conv_fps_tiny   2 - convert in/T.bvh -o out/o.bvh --fps 1e-300   # JUDGEMENT: 1 frame per 1e300 s: refused
t conv_fps_digits 2 - convert in/T.bvh -o out/o.bvh --fps "$DIGITS"
t conv_fps_text   2 - convert in/T.bvh -o out/o.bvh --fps abc
t clean_fps_nan   2 - clean in/T.bvh -o out/o.bvh --joints $U --fps nan
t clean_fps_1e6   2 - clean in/T.bvh -o out/o.bvh --joints $U --fps 1e6    # JUDGEMENT
t eval_vmax_nan   2 - eval in/T.bvh --velocity-max nan
t eval_vmax_inf   2 - eval in/T.bvh --velocity-max inf
t eval_amax_nan   2 - eval in/T.bvh --acceleration-max nan
t eval_bins_0     2 - eval in/T.bvh --bins 0
t eval_seam_0     2 - eval in/T.bvh --seam-every 0
t eval_fps_nan    2 - eval in/T.bvh --fps nan
t eval_fps_1e6    2 - eval in/T.bvh --fps 1e6
t eval_fps_tiny   1 has:at\ least\ 4 eval in/T.bvh --fps 0.2     # 10 s at 0.2 fps: 2 frames; jerk needs 4
t eval_preset_bad 2 - eval in/T.bvh --preset genea2099
t eval_preset_fps 2 - eval in/T.bvh --preset genea2022 --fps 30
t eval_preset_trinity 1 has:p_r_scap eval in/T.bvh --preset genea2022
t eval_ref_mixed  1 has:one\ skeleton eval in/T.bvh --reference in/T.bvh "$W/in/genea.bvh"
t ff_fps_nan      2 - from-features in/T.bvh --skeleton in/T.bvh -o out/o.bvh --fps nan

# --- windows: overflow of start + step, zero and negative sizes
# JUDGEMENT: a step or window longer than the clip is valid (one window / none): 0, no overflow.
t clean_step_max   0 - clean in/T.bvh -o out/o.bvh --joints $U --step 2147483647
t clean_step_big   0 - clean in/T.bvh -o out/o.bvh --joints $U --step 2147483600
t clean_step_0     2 - clean in/T.bvh -o out/o.bvh --joints $U --step 0
t clean_step_neg   2 - clean in/T.bvh -o out/o.bvh --joints $U --step -1
t clean_step_2p64  2 - clean in/T.bvh -o out/o.bvh --joints $U --step 18446744073709551617
t clean_window_0   2 - clean in/T.bvh -o out/o.bvh --joints $U --window 0
t clean_window_neg 2 - clean in/T.bvh -o out/o.bvh --joints $U --window -1
t clean_window_max 0 - clean in/T.bvh -o out/o.bvh --joints $U --window 2147483647 --transcript in/T.tsv
t clean_minw_neg   2 - clean in/T.bvh -o out/o.bvh --joints $U --min-words -1
t ds_motion_only   0 maxl:10,exists:out/ds/index.json,absent:out/ds/audio.npy dataset build in/mocap -o out/ds --joints $U --motion-only
t ds_no_speech     1 maxl:10,has:--motion-only,absent:out/ds dataset build in/mocap -o out/ds --joints $U
t ds_two_rigs      1 maxl:10,has:in/two_rigs/a.bvh,has:rests,absent:out/ds dataset build in/two_rigs -o out/ds --joints $U --motion-only
t rt_onto_input    3 maxl:5 retarget in/T.bvh --to in/T.bvh -o in/T.bvh
t rt_bad_target    1 maxl:5,absent:out/rt.bvh retarget in/T.bvh --to in/genea.bvh --map in/T.bvh -o out/rt.bvh
t rt_glb           0 exists:out/rt.glb retarget in/T.bvh --to in/genea.bvh -o out/rt.glb
t rt_fbx           2 maxl:5,absent:out/rt.fbx retarget in/T.bvh --to in/genea.bvh -o out/rt.fbx
t rt_noise_glb     1 maxl:5,has:in/noise.glb,absent:out/rt2.glb retarget in/T.bvh --to in/noise.glb -o out/rt2.glb
t rt_noise_fbx     1 maxl:5,has:in/noise.fbx,absent:out/rt4.bvh retarget in/T.bvh --to in/noise.fbx -o out/rt4.bvh
t rt_noise_dae     1 maxl:5,has:in/noise.dae,absent:out/rt5.bvh retarget in/T.bvh --to in/noise.dae -o out/rt5.bvh
t rt_oom_dae       1 maxl:5,has:in/oom.dae,absent:out/rt6.bvh retarget in/T.bvh --to in/oom.dae -o out/rt6.bvh
t rt_trunc_glb     1 maxl:5,has:in/trunc.glb,absent:out/rt3.glb retarget in/T.bvh --to in/trunc.glb -o out/rt3.glb
t video_mp4        0 exists:out/v.mp4 video in/T.bvh --audio in/T.wav -o out/v.mp4 --size 64x48 --fps 5
t video_avi        2 maxl:5,absent:out/v.avi video in/T.bvh -o out/v.avi
t video_pattern_s  2 maxl:5 video in/T.bvh -o out/%s.png
t video_pattern_2  2 maxl:5 video in/T.bvh -o out/%d%d.png
t video_pattern_w  2 maxl:5 video in/T.bvh -o out/%0999999d.png
t video_pattern_bvh 2 maxl:5 video in/T.bvh -o in/T%d.bvh
t video_size_odd   2 absent:out/v2.mp4 video in/T.bvh -o out/v2.mp4 --size 63x48
t video_size_huge  2 absent:out/v2.mp4 video in/T.bvh -o out/v2.mp4 --size 999999x48
t video_size_0     2 absent:out/v2.mp4 video in/T.bvh -o out/v2.mp4 --size 0x0
t video_fps_0      2 absent:out/v2.mp4 video in/T.bvh -o out/v2.mp4 --fps 0
t video_fps_huge   2 absent:out/v2.mp4 video in/T.bvh -o out/v2.mp4 --fps 100000
t video_noise_wav  1 maxl:5,has:in/noise.glb,absent:out/v2.mp4 video in/T.bvh --audio in/noise.glb -o out/v2.mp4
t video_onto_in    2 maxl:5 video in/T.bvh -o in/T.bvh
t video_size_big   2 absent:out/v2.mp4 video in/T.bvh -o out/v2.mp4 --size 20000x48
t view_audio       0 exists:out/va.html view in/T.bvh --audio in/T.wav -o out/va.html
t view_noise_wav   1 maxl:5,has:in/noise.glb,absent:out/v3.html view in/T.bvh --audio in/noise.glb -o out/v3.html
t view_avi         2 maxl:5,absent:out/v3.avi view in/T.bvh -o out/v3.avi
t view_pitch_huge  2 absent:out/v3.html view in/T.bvh -o out/v3.html --pitch 1e300
t view_yaw_nan     2 absent:out/v3.html view in/T.bvh -o out/v3.html --yaw nan
t export_glb       0 exists:out/e.glb export in/T.bvh -o out/e.glb
t rt_onto_glb_to   3 maxl:5 retarget in/T.bvh --to in/noise.glb -o in/noise.glb
t export_fbx       2 maxl:5,absent:out/e.fbx export in/T.bvh -o out/e.fbx
t export_scale_0   2 absent:out/e0.glb export in/T.bvh -o out/e0.glb --scale 0
t export_scale_nan 2 absent:out/e0.glb export in/T.bvh -o out/e0.glb --scale nan
t export_scale_inf 2 absent:out/e0.glb export in/T.bvh -o out/e0.glb --scale inf
t export_fps_huge  2 absent:out/e0.glb export in/T.bvh -o out/e0.glb --fps 1e6
t export_up_x      2 absent:out/e0.glb export in/T.bvh -o out/e0.glb --up x
t export_trunc     1 maxl:5,absent:out/e0.glb export in/trunc.glb -o out/e0.glb
t ds_step_max      0 maxl:10,exists:out/ds/index.json dataset build in/takes -o out/ds --joints $U --step 2147483647 --min-words 0

# --- unbounded sizes in dataset build (bad flag values: 2; nothing left behind)
t ds_fps_1e6       2 absent:out/ds dataset build in/takes -o out/ds --joints $U --fps 1e6       # JUDGEMENT: huge flag
t ds_arate_max     2 absent:out/ds dataset build in/takes -o out/ds --joints $U --audio-rate 2147483647
t ds_atol_nan      2 absent:out/ds dataset build in/takes -o out/ds --joints $U --audio-tolerance nan
# one broken take among good ones: reported and skipped, exit 1 at the end, the dataset of the good takes is there
t ds_broken_ft1e6  1 maxl:10,has:demo_002,exists:out/ds/index.json dataset build in/takes_ft1e6 -o out/ds --joints $U
t ds_broken_denorm 1 maxl:10,has:demo_002,exists:out/ds/index.json dataset build in/takes_denorm -o out/ds --joints $U
t ds_broken_ftnan  1 maxl:10,has:demo_002,exists:out/ds/index.json dataset build in/takes_ftnan -o out/ds --joints $U
t ds_broken_trunc  1 maxl:10,has:demo_002,exists:out/ds/index.json dataset build in/takes_trunc -o out/ds --joints $U
t ds_broken_strict 1 maxl:10,has:demo_002,absent:out/ds dataset build in/takes_ft1e6 -o out/ds --joints $U --strict

# --- render sizes (data-spec/render.md: each side 32..4096, height >= 48)
# JUDGEMENT: 100 poses of 4096x4096 is a 1.6 G-pixel sheet: refused with a limit message as a bad command line (2).
t render_huge      2 limit render in/T.bvh -o out/o.png --size 4096x4096 --poses 100
t render_gif_huge  2 limit render in/T.bvh in/T.bvh in/T.bvh in/T.bvh in/T.bvh -o out/o.gif --size 4096x4096   # JUDGEMENT: 5 panels of 4096x4096 = 84 M pixels > 2^26
t render_size_neg  2 - render in/T.bvh -o out/o.png --size -5x100
t render_size_0    2 - render in/T.bvh -o out/o.png --size 0x0
t render_size_4097 2 - render in/T.bvh -o out/o.png --size 4097x320
t render_size_big  2 - render in/T.bvh -o out/o.png --size 99999999999999x100
t render_size_long 2 - render in/T.bvh -o out/o.png --size "$LONG"
t render_poses_0   2 - render in/T.bvh -o out/o.png --poses 0
t render_poses_neg 2 - render in/T.bvh -o out/o.png --poses -3
t render_every_0   2 - render in/T.bvh -o out/o.gif --every 0
t render_pitch_nan 2 - render in/T.bvh -o out/o.png --pitch nan
t render_yaw_nan   2 - render in/T.bvh -o out/o.png --yaw nan
t render_yaw_inf   2 - render in/T.bvh -o out/o.png --yaw inf
t render_badext    2 - render in/T.bvh -o out/o.txt

# --- audio: 22 h at 1 Hz, NaN / inf float samples, truncated, rate 0
t eval_wav_1hz     1 tmo:60,has:slow.wav eval in/T.bvh --audio in/slow.wav   # JUDGEMENT: unusable rate: refused
t eval_wav_nan     1 has:nan.wav eval in/T.bvh --audio in/nan.wav
t eval_wav_inf     1 has:inf.wav eval in/T.bvh --audio in/inf.wav             # JUDGEMENT: like NaN
t eval_wav_trunc   1 has:trunc.wav eval in/T.bvh --audio in/trunc.wav
t eval_wav_rate0   1 has:rate0.wav eval in/T.bvh --audio in/rate0.wav
t eval_wav_dir     1 'has:cannot open' eval in/T.bvh --audio in/adir.bvh
t eval_wav_bvh     1 has:T.bvh eval in/T.bvh --audio in/T.bvh
t gen_wav_nan      1 torch,has:nan.wav generate --codec in/M.model --prior in/P.prior --audio in/nan.wav -o out/g.bvh
t gen_wav_1hz      1 torch,tmo:60,has:slow.wav generate --codec in/M.model --prior in/P.prior --audio in/slow.wav -o out/g.bvh

# --- token files
for v in 2p31 1e30 frac 2p63 neg; do
  t decode_tok_$v  1 torch,has:tok_$v.tokens: decode in/tok_$v.tokens --model in/M.model -o out/d.bvh
done
t decode_tok_huge   1 torch,has:tok_huge.tokens decode in/tok_huge.tokens --model in/M.model -o out/d.bvh
t decode_tok_frames 1 torch,has:tok_frames.tokens decode in/tok_frames.tokens --model in/M.model -o out/d.bvh
# JUDGEMENT: fps is one of the model's cleaning options (data-spec/tokens.md): tokens at 30 fps are refused.
t decode_tok_fps30  1 torch,has:tok_fps30.tokens decode in/tok_fps30.tokens --model in/M.model -o out/d.bvh
t decode_tok_trunc  1 torch,has:tok_trunc.tokens decode in/tok_trunc.tokens --model in/M.model -o out/d.bvh
t decode_tok_empty  1 torch,has:tok_empty.tokens decode in/tok_empty.tokens --model in/M.model -o out/d.bvh
t decode_tok_dir    1 torch,has:adir.tokens decode in/adir.tokens --model in/M.model -o out/d.bvh
t decode_model_bvh  1 torch,has:T.bvh decode in/TOK.tokens --model in/T.bvh -o out/d.bvh
t decode_tmpl_trunc 1 torch,has:trunc.bvh decode in/TOK.tokens --model in/M.model -o out/d.bvh --template in/trunc.bvh

# --- YAML configs with inf / nan / huge numbers: refused when read (1), before any training
t codec_lr_inf     1 torch,tmo:30,has:learning_rate codec train --dataset in/DS --codec vqvae --config in/lr_inf.yaml -o out/m.model --steps 1
t codec_lr_nan     1 torch,tmo:30,has:learning_rate codec train --dataset in/DS --codec vqvae --config in/lr_nan.yaml -o out/m.model --steps 1
t codec_lr_ninf    1 torch,tmo:30,has:learning_rate codec train --dataset in/DS --codec vqvae --config in/lr_ninf.yaml -o out/m.model --steps 1
t codec_width_huge 1 torch,tmo:30,has:width codec train --dataset in/DS --codec vqvae --config in/codec_wide.yaml -o out/m.model --steps 1
t codec_batch_huge 1 torch,tmo:30,has:batch_size codec train --dataset in/DS --codec vqvae --config in/codec_batch.yaml -o out/m.model --steps 1
t prior_width_huge 1 torch,tmo:60,maxl:8,has:width prior train --dataset in/DS --codec in/M.model --config in/prior_wide.yaml -o out/p.prior --steps 1 --cache out/cache
t prior_lr_nan     1 torch,tmo:60,maxl:8,has:learning_rate prior train --dataset in/DS --codec in/M.model --config in/lr_nan.yaml -o out/p.prior --steps 1 --cache out/cache

# --- non-UTF-8 bytes (0xE9): accepted (0), every JSON / HTML written is valid UTF-8
t cafe_info        0 - info "$CAFE"
t cafe_view        0 utf8:out/v.html view "$CAFE" -o out/v.html
t cafe_eval_json   0 json:out/e.json eval "$CAFE" --json out/e.json
t cafe_tokenize    0 torch,json:out/t.tokens tokenize "$CAFE" --model in/M.model -o out/t.tokens
t cafe_convert     0 - convert "$CAFE" -o out/o.bvh --fps 20
t joint_info       0 - info in/J.bvh
t joint_eval_json  0 json:out/e.json eval in/J.bvh --json out/e.json
t joint_view       0 utf8:out/v.html view in/J.bvh -o out/v.html
t joint_convert    0 - convert in/J.bvh -o out/o.bvh --fps 20 --features out/o.npy
t tsv_l1_clean     0 - clean in/T.bvh --transcript in/L1.tsv -o out/c.bvh --joints $U
t tsv_l1_dataset   0 maxl:10,json:out/ds/vocab.json,json:out/ds/index.json dataset build in/takes_l1 -o out/ds --joints $U
t tsv_l1_generate  0 torch,maxl:10 generate --codec in/M.model --prior in/P.prior --audio in/T.wav --transcript in/L1.tsv -o out/g.bvh
t tg_l1_clean      0 - clean in/T.bvh --transcript in/L1.TextGrid -o out/c.bvh --joints $U
t tg_utf16_clean   0 - clean in/T.bvh --transcript in/U16.TextGrid -o out/c.bvh --joints $U
t tg_l1_dataset    0 maxl:10,json:out/ds/vocab.json,json:out/ds/index.json dataset build in/takes_tg -o out/ds --joints $U
t tg_trunc_clean   1 - clean in/T.bvh --transcript in/trunc.TextGrid -o out/c.bvh --joints $U
t tg_count_huge    1 - clean in/T.bvh --transcript in/huge.TextGrid -o out/c.bvh --joints $U
t tg_binary        1 - clean in/T.bvh --transcript in/bin.TextGrid -o out/c.bvh --joints $U
t tg_tier_missing  1 - clean in/T.bvh --transcript in/L1.TextGrid -o out/c.bvh --joints $U --textgrid-tier nope
t tg_onto_input    3 - clean in/T.bvh --transcript in/L1.TextGrid -o in/L1.TextGrid --joints $U

# --- plugins
t plug_half        1 plugin,has:half.so plugins --plugin "$W/in/half.so"
t plug_half_path   1 plugin,has:half.so,env:BVHTOK_PLUGIN_PATH=$W/in/plugdir plugins
t plug_text        1 has:text.so plugins --plugin "$W/in/text.so"
t plug_dir         1 has:dir.so plugins --plugin "$W/in/dir.so"      # JUDGEMENT: a directory as a file input: 1
t plug_missing     1 'has:cannot open' plugins --plugin "$W/in/nope.so"
t plug_relative    0 plugin plugins --plugin in/A.so                 # an existing relative path must load
# the same library twice: accepted once (0) or refused with a message (1)
t plug_twice_same  '0|1' plugin plugins --plugin "$W/in/A.so" --plugin "$W/in/A.so"
t plug_twice_copy  '0|1' plugin plugins --plugin "$W/in/A.so" --plugin "$W/in/B.so"
t plug_path_two    '0|1' plugin,env:BVHTOK_PLUGIN_PATH=$W/in/plugdir_two plugins
t plug_path_and_flag '0|1' plugin,env:BVHTOK_PLUGIN_PATH=$W/in/plugdir_two plugins --plugin "$W/in/A.so"
t plug_not_plugin  1 has:T.bvh plugins --plugin "$W/in/T.bvh"

# --- outputs onto inputs: refused (3), the input unchanged
t conv_self        3 - convert in/T.bvh -o in/T.bvh
t conv_self_fps    3 - convert in/T.bvh -o in/T.bvh --fps 20
t conv_feat_self   3 - convert in/T.bvh -o out/o.bvh --features in/T.bvh
t conv_feat_out    3 - convert in/T.bvh -o out/o.bvh --features out/o.bvh   # both outputs one file
t conv_symlink     3 symlink convert in/T.bvh -o sp/L.bvh --fps 20
t conv_dir_self    3 - convert in/takes -o in/takes --fps 20
t conv_dir_inside  3 - convert in/takes -o in/takes/trn/bvh --fps 20        # JUDGEMENT: output below the input folder
t clean_self       3 - clean in/T.bvh -o in/T.bvh --joints $U
t clean_tsv_self   3 - clean in/T.bvh --transcript in/T.tsv -o in/T.tsv --joints $U
t ff_self          3 - from-features in/T20.npy --skeleton in/T20.bvh -o in/T20.bvh
t ff_self_npy      3 - from-features in/T20.npy --skeleton in/T20.bvh -o in/T20.npy
t eval_json_self   3 - eval in/T.bvh --json in/T.bvh
t eval_plot_self   3 - eval in/T.bvh --plot in/T.bvh
t eval_json_wav    3 - eval in/T.bvh --audio in/T.wav --json in/T.wav
t view_self        3 - view in/T.bvh -o in/T.bvh
t render_symlink   3 symlink render in/T.bvh -o sp/L.png
t tokenize_self    3 torch tokenize in/T.bvh --model in/M.model -o in/M.model
t tokenize_in      3 torch tokenize in/T.bvh --model in/M.model -o in/T.bvh
t decode_self      3 torch decode in/TOK.tokens --model in/M.model -o in/TOK.tokens
t decode_model     3 torch decode in/TOK.tokens --model in/M.model -o in/M.model
t decode_template  3 torch decode in/TOK.tokens --model in/M.model -o in/T.bvh --template in/T.bvh
t gen_onto_audio   3 torch generate --codec in/M.model --prior in/P.prior --audio in/T.wav -o in/T.wav
t gen_onto_prior   3 torch generate --codec in/M.model --prior in/P.prior --audio in/T.wav -o in/P.prior
t codec_eval_self  3 torch,tmo:60 codec eval --model in/M.model --dataset in/DS --json in/M.model
t fgd_train_self   3 torch,tmo:60 eval train-fgd in/T.bvh -o in/T.bvh --steps 1
t codec_train_ds   3 torch,tmo:30 codec train --dataset in/DS --codec vqvae -o in/DS --steps 1
t ds_self          3 - dataset build in/takes -o in/takes --joints $U --force
t ds_onto_file     3 - dataset build in/takes -o in/F.txt --joints $U --force
t ds_inside        3 - dataset build in/takes -o in/takes/trn --joints $U --force
t ds_around        3 - dataset build in/outer/takes -o in/outer --joints $U --force
t ds_onto_ds       3 maxl:10 dataset build in/takes -o in/DS --joints $U   # no --force: must not replace it
# Unwritable outputs: a path below a regular file (ENOTDIR). Not /nonexistent_dir: as root a program that
# creates parent folders would make it, outside the scratch folder.
t ds_nodir         3 - dataset build in/takes -o in/F.txt/ds --joints $U
t conv_nodir       3 - convert in/T.bvh -o in/F.txt/o.bvh
t conv_longpath    3 - convert in/T.bvh -o "$LONGDIR/o.bvh"
t conv_outdir      3 - convert in/T.bvh -o out                             # an existing directory as the output file
t codec_train_nodir 3 torch,tmo:30 codec train --dataset in/DS --codec vqvae -o in/F.txt/x.model --steps 1000000
t prior_train_nodir 3 torch,tmo:30 prior train --dataset in/DS --codec in/M.model -o in/F.txt/x.prior --steps 1000000 --cache out/cache
t fgd_train_nodir   3 torch,tmo:30 eval train-fgd in/takes -o in/F.txt/x.fgd --steps 1000000

# --- outputs onto a char device node (written through, still a device) and onto a FIFO with a reader
t conv_chardev     0 chardev convert in/T.bvh -o sp/null --fps 20
t eval_json_dev    0 chardev eval in/T.bvh --json sp/null
t view_chardev     0 chardev view in/T.bvh -o sp/null
t clean_chardev    0 chardev clean in/T.bvh -o sp/null --joints $U
t conv_fifo        0 fifo convert in/T.bvh -o sp/fifo --fps 20
t eval_json_fifo   0 fifo eval in/T.bvh --json sp/fifo
t view_fifo        0 fifo view in/T.bvh -o sp/fifo
t decode_fifo      0 torch,fifo decode in/TOK.tokens --model in/M.model -o sp/fifo

# --- missing inputs: 1, "cannot open" in the message
t miss_info        1 'has:cannot open' info in/nope.bvh
t miss_convert     1 'has:cannot open' convert in/nope.bvh -o out/o.bvh
t miss_clean       1 'has:cannot open' clean in/nope.bvh -o out/o.bvh --joints $U
t miss_clean_tsv   1 'has:cannot open' clean in/T.bvh --transcript in/nope.tsv -o out/o.bvh --joints $U
t miss_eval        1 'has:cannot open' eval in/nope.bvh
t miss_render      1 'has:cannot open' render in/nope.bvh -o out/o.png
t miss_view        1 'has:cannot open' view in/nope.bvh -o out/o.html
t miss_ds          1 'has:cannot open' dataset build in/nope -o out/ds --joints $U
t miss_dsinfo      1 'has:cannot open' dataset info in/nope
t miss_subset      '1|2' has:nope.yaml convert in/T.bvh -o out/o.bvh --joints in/nope.yaml
t miss_ff          1 'has:cannot open' from-features in/nope.npy --skeleton in/T.bvh -o out/o.bvh
t miss_decode      1 'torch,has:cannot open' decode in/nope.tokens --model in/M.model -o out/d.bvh
t miss_model       1 'torch,has:cannot open' tokenize in/T.bvh --model in/nope.model -o out/t.tokens
t miss_fgd         1 'torch,has:cannot open' eval in/T.bvh --reference in/V.bvh --fgd in/nope.fgd
t miss_ref         1 'has:cannot open' eval in/T.bvh --reference in/nope.bvh
t info_longname    1 - info "in/$LONG.bvh"

# --- truncated, empty, binary files, a directory given as a file
t trunc_info       1 has:trunc.bvh: info in/trunc.bvh      # JUDGEMENT: a row cut short is an error even without --strict
t trunc_convert    1 has:trunc.bvh: convert in/trunc.bvh -o out/o.bvh
t nomotion_info    1 has:nomotion.bvh: info in/nomotion.bvh
t midhier_info     1 has:midhier.bvh: info in/midhier.bvh
t midhier_eval     1 has:midhier.bvh: eval in/midhier.bvh
t empty_info       1 has:empty.bvh info in/empty.bvh
t empty_render     1 has:empty.bvh render in/empty.bvh -o out/o.png
t empty_view       1 has:empty.bvh view in/empty.bvh -o out/o.html
t binary_info      1 has:binary.bvh info in/binary.bvh
t binary_clean     1 has:binary.bvh clean in/binary.bvh -o out/o.bvh --joints $U
t dir_info         1 has:adir.bvh info in/adir.bvh           # JUDGEMENT: a directory for a file: invalid input (1)
t dir_clean        1 has:adir.bvh clean in/adir.bvh -o out/o.bvh --joints $U
t dir_render       1 has:adir.bvh render in/adir.bvh -o out/o.png
t dir_view         1 has:adir.bvh view in/adir.bvh -o out/o.html
t ds_info_notds    1 has:takes dataset info in/takes
t fgd_eval_model   1 torch,has:M.model eval in/T.bvh --reference in/V.bvh --fgd in/M.model
t fgd_eval_ft1e6   '0|1' torch eval in/ft_1e6.bvh --reference in/V.bvh --fgd in/F.fgd
t fgd_eval_denorm  1 torch,has:ft_denorm.bvh eval in/ft_denorm.bvh --reference in/V.bvh --fgd in/F.fgd
t tokenize_ft1e6   1 torch,has:ft_1e6.bvh tokenize in/ft_1e6.bvh --model in/M.model -o out/t.tokens
t tokenize_trunc   1 torch,has:trunc.bvh tokenize in/trunc.bvh --model in/M.model -o out/t.tokens

# --- the command line itself
t cli_none         2 -
t cli_unknown_cmd  2 - frobnicate
t cli_unknown_flag 2 - info in/T.bvh --bogus
t cli_unknown_flag2 2 - convert in/T.bvh -o out/o.bvh --fpz 20
t cli_missing_val  2 - convert in/T.bvh -o out/o.bvh --fps
t cli_missing_out  2 - convert in/T.bvh
t cli_repeat_o     2 - convert in/T.bvh -o out/a.bvh -o out/b.bvh   # a single-valued flag given twice is refused
t cli_repeat_fps   '0|2' - convert in/T.bvh -o out/o.bvh --fps 20 --fps 30
t cli_bad_joints   2 - convert in/T.bvh -o out/o.bvh --joints no-such-preset   # neither a preset nor a file: a bad command line
t cli_long_flag    2 - info in/T.bvh "--$LONG"
t cli_long_resample 2 - convert in/T.bvh -o out/o.bvh --resample "$LONG"
t cli_decimate_odd '1|2' - convert in/T.bvh -o out/o.bvh --fps 7 --resample decimate   # non-integer ratio
t cli_jobs_huge    '0|2' - convert in/takes -o out/c --jobs 4294967295
t cli_view_conflict 2 - render in/T.bvh -o out/o.png --view side --yaw 30
t gen_samples_0    2 torch generate --codec in/M.model --prior in/P.prior --audio in/T.wav -o out/g.bvh --samples 0
t gen_temp_nan     2 torch generate --codec in/M.model --prior in/P.prior --audio in/T.wav -o out/g.bvh --temperature nan
t gen_temp_inf     2 torch generate --codec in/M.model --prior in/P.prior --audio in/T.wav -o out/g.bvh --temperature inf
t gen_topk_huge    '0|2' torch generate --codec in/M.model --prior in/P.prior --audio in/T.wav -o out/g.bvh --top-k 2147483647
t codec_dist_nan   2 torch codec train --dataset in/DS --codec vqvae -o out/m.model --steps 1 --dist-timeout nan
t fgd_chunks_neg   2 torch eval train-fgd in/takes -o out/f.fgd --chunks -30 --steps 1
t fgd_fps_nan      2 torch eval train-fgd in/takes -o out/f.fgd --fps nan --steps 1

# ------------------------------------------------------------------------------------------ summary
echo
total=$((n_ok + n_fail + n_skip))
echo "hostile: $total cases: $n_ok ok, $n_fail failed, $n_skip left out"
for r in "${!SKIP_REASONS[@]}"; do echo "  left out ${SKIP_REASONS[$r]}: $r"; done
if [ "$n_fail" -gt 0 ]; then
  echo "failed: ${FAILED[*]}"
  exit 1
fi
exit 0
