#!/usr/bin/env bash
# Fuzzes the readers with libFuzzer: the BVH reader (and the writer, FK and joint subsets on what it
# accepts), the transcript readers (GENEA TSV, with and without --tsv-spaces, and speech-to-text JSON),
# the Praat TextGrid reader, the audio reader (libsndfile + libsoxr), the token file, the model/prior/FGD containers, the YAML
# configs, the .vec word vectors, the dataset index, glTF characters (tinygltf) and FBX/Collada characters (assimp). Each harness says what it checks at its top.
#
# Usage:
#   scripts/fuzz.sh [SECONDS] [NAME|all]
#       build, seed a fresh corpus, fuzz. NAME is one of bvh, transcript, textgrid, wav, tokens, model,
#       config, vec, index, gltf, character. SECONDS (default 60) is the total fuzzing time: `all` (the default) gives each
#       harness an equal share of it (rounded up), one after the other.
#   scripts/fuzz.sh --repro [NAME|all] FILE...
#       build, then run the harness(es) once on each FILE (a saved crash); default all
#   For a fixed number of executions instead of a time: FUZZ_ARGS=-runs=1000000 scripts/fuzz.sh 100000 NAME
#   (libFuzzer stops at whichever limit comes first, so give SECONDS generously).
#
# Needs clang++ with libFuzzer (Debian: clang libclang-rt-dev; see scripts/install-deps.sh), Eigen,
# yaml-cpp, zlib, the header-only nlohmann-json3-dev, and libsndfile and libsoxr (wav). No CMake: every
# source is compiled with clang++ -fsanitize=fuzzer-no-link,address,undefined (UB aborts too), all CPUs
# at once (FUZZ_JOBS to limit), and each harness linked with -fsanitize=fuzzer:
#   harness     reader(s)                          sources besides the harness and base/src/*.cpp    max_len
#   bvh         parse_bvh (+ writer, FK, subsets)  skeleton/src/*.cpp                                4096
#   transcript  parse_transcript_tsv/_json         motion/src/{transcript,textgrid}.cpp skeleton/...  4096
#   textgrid    parse_textgrid (+ tier choice)     motion/src/{textgrid,transcript}.cpp skeleton/...  4096
#   wav         read_audio, read_audio_at          audio/src/audio.cpp (+ -lsndfile -lsoxr)          16384
#   tokens      read_token_file (+ writer)         pipeline/src/tokens.cpp and what it links against: 8192
#                                                  11 motion/src files, skeleton/src/*.cpp, audio, the
#                                                  plugin Tensor (+ -lsndfile -lsoxr -lz)
#   model       read_model_file, read_prior_file,  pipeline/src/{model_file,prior_file,fgd_model,      16384
#               read_fgd_model_file (+ writers)    section_file}.cpp, metrics/src, plugins/src and the
#                                                  tokens dependencies (+ -lz -ldl)
#   config      config::read_sections,             codec/src/{codec,parts}_config.cpp                 4096
#               parse_codec_config,                prior/src/prior_config.cpp plugins/src/precision.cpp skeleton/src/*.cpp
#               parse_parts_config, parse_prior_config, load_joint_subset
#   vec         read_word_vectors                  motion/src/word_vectors.cpp                        4096
#   index       read_dataset_index                 motion/src/dataset_index.cpp                       8192
#   gltf        read_gltf_character (tinygltf)     interchange/src/*.cpp skeleton/src/*.cpp           16384
#   character   read_assimp_character (FBX, DAE)   interchange/src/*.cpp skeleton/src/*.cpp (+ -lassimp) 32768
# (every harness also links -lyaml-cpp, which base/src needs). Harness files: tests/fuzz/fuzz_NAME_reader.cpp.
# The path-based readers (all but bvh and transcript) get each input through a memfd
# ("/proc/self/fd/N") or, for index, a per-process folder in /dev/shm (tests/fuzz/fuzz_files.hpp).
# Everything it writes goes to build-fuzz/:
#   obj/              one object per source (rebuilt when the source or a header under a module's include/
#                     (or tests/fuzz/ for the harnesses) is newer, or always with FUZZ_REBUILD=1)
#   fuzz_NAME_reader  the harnesses (relinked when an object is newer)
#   corpus/           bvh: created fresh each run from tests/fuzz/seeds/ and the small *.bvh files
#                     (<= max_len bytes) under data/ and tests/corpus/ (tests/corpus/fuzz-crashes/ excluded)
#   corpus-NAME/      every other harness: created fresh each run from tests/fuzz/NAME_seeds/ and the small
#                     files of its kind (see configure) under data/, tests/data/ and tests/corpus/
#   dictionaries      tests/fuzz/bvh.dict, tests/fuzz/transcript_seeds/transcript.dict, tests/fuzz/NAME.dict
#                     (read, not written)
#   artifacts/        crash-*, leak-*, timeout-*, oom-* inputs libFuzzer saves (NAME-crash-* and so on for
#                     every harness but bvh)
#   fuzz.log, fuzz-NAME.log
#                     libFuzzer's full output
# Environment: CXX (default clang++), FUZZ_REBUILD=1, FUZZ_JOBS (compile jobs, default all CPUs),
# FUZZ_ARGS (extra libFuzzer flags, for every harness; e.g. '-fork=1 -ignore_crashes=1' to go on past
# a known crash: any saved input still fails the run), LSAN_OPTIONS (default: the suppressions in
# tests/fuzz/lsan.supp, leaks inside libsndfile's codec libraries).
# Last line of each harness on success: "fuzz: N executions in S s, no crash". When libFuzzer finds a
# crash, leak, timeout or OOM the script prints the saved input(s) and exits with libFuzzer's exit code
# (harnesses after it are not run); keep a reproducer by copying it to tests/corpus/fuzz-crashes/ and
# check it with --repro.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

CXX="${CXX:-clang++}"
out=build-fuzz
artifacts="$out/artifacts"
mkdir -p "$out"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# Leaks inside libsndfile's codec libraries (libvorbis, libFLAC, ...) are not bvhtok's: see the file.
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0}"

# --- per-harness settings ----------------------------------------------------------------------------
# Sets: bin, sources (array), libs (array), corpus, log, prefix (artifact name prefix), seed_dirs
# (array), seed_find (find(1) name tests, array), dict, max_len (libFuzzer -max_len and the largest
# seed file taken).
harness_names="bvh, transcript, textgrid, wav, tokens, model, config, vec, index, gltf, character"
all_harnesses="bvh transcript textgrid wav tokens model config vec index gltf character"
configure() {
  # Defaults shared by most harnesses; each case overrides what differs.
  max_len=4096
  libs=(-lyaml-cpp)
  bin="$out/fuzz_$1_reader"
  corpus="$out/corpus-$1"
  log="$out/fuzz-$1.log"
  prefix="$artifacts/$1-"
  dict="tests/fuzz/$1.dict"
  seed_dirs=("tests/fuzz/$1_seeds" data tests/data tests/corpus)
  run_args=()  # extra libFuzzer flags of this harness
  asan_options=""  # extra ASAN_OPTIONS of this harness
  # What pipeline/src/tokens.cpp links against (found by adding sources until it linked): the dataset
  # cleaning of motion/, which reads audio, transcripts and .npy files, and the plugin Tensor.
  # Plain C++ all of it (no libtorch).
  local dataset_sources=(motion/src/{dataset,dataset_take,dataset_reader,dataset_index,npy,transcript,textgrid,root,window,model_features,mirror,resample}.cpp
                         skeleton/src/*.cpp audio/src/audio.cpp plugins/src/tensor.cpp plugins/src/token_streams.cpp)
  case "$1" in
    bvh)
      sources=(tests/fuzz/fuzz_bvh_reader.cpp skeleton/src/*.cpp base/src/*.cpp)
      corpus="$out/corpus"
      log="$out/fuzz.log"
      prefix="$artifacts/"
      seed_dirs=(tests/fuzz/seeds data tests/corpus)
      seed_find=(-name '*.bvh')
      dict=tests/fuzz/bvh.dict
      ;;
    transcript)
      sources=(tests/fuzz/fuzz_transcript_reader.cpp motion/src/transcript.cpp motion/src/textgrid.cpp skeleton/src/*.cpp
               base/src/*.cpp)
      seed_dirs=(tests/fuzz/transcript_seeds data tests/corpus)
      seed_find=(\( -name '*.tsv' -o -name '*.json' \))
      dict=tests/fuzz/transcript_seeds/transcript.dict  # beside the seeds, not one of them
      ;;
    textgrid)
      sources=(tests/fuzz/fuzz_textgrid_reader.cpp motion/src/textgrid.cpp motion/src/transcript.cpp skeleton/src/*.cpp
               base/src/*.cpp)
      seed_find=(-iname '*.TextGrid')
      ;;
    wav)
      sources=(tests/fuzz/fuzz_wav_reader.cpp audio/src/audio.cpp base/src/*.cpp)
      libs=(-lyaml-cpp -lsndfile -lsoxr)
      seed_find=(\( -iname '*.wav' -o -iname '*.aif*' -o -iname '*.au' -o -iname '*.flac' -o -iname '*.caf' -o -iname '*.w64' -o -iname '*.oga' -o -iname '*.ogg' \))
      max_len=16384
      ;;
    tokens)
      sources=(tests/fuzz/fuzz_tokens_reader.cpp pipeline/src/tokens.cpp pipeline/src/stream_json.cpp "${dataset_sources[@]}" base/src/*.cpp)
      libs=(-lyaml-cpp -lsndfile -lsoxr -lz)
      seed_find=(-name '*.tokens')
      max_len=8192
      ;;
    model)
      sources=(tests/fuzz/fuzz_model_reader.cpp pipeline/src/model_file.cpp pipeline/src/prior_file.cpp
               pipeline/src/fgd_model.cpp pipeline/src/section_file.cpp pipeline/src/stream_json.cpp metrics/src/*.cpp plugins/src/*.cpp
               "${dataset_sources[@]}" base/src/*.cpp)
      libs=(-lyaml-cpp -lsndfile -lsoxr -lz -ldl)
      seed_find=(\( -name '*.model' -o -name '*.prior' -o -name '*.fgd' -o -name '*.ckpt' \))
      max_len=16384
      ;;
    config)
      sources=(tests/fuzz/fuzz_config_reader.cpp codec/src/codec_config.cpp codec/src/parts_config.cpp prior/src/prior_config.cpp
               plugins/src/precision.cpp skeleton/src/*.cpp base/src/*.cpp)
      seed_find=(\( -name '*.yaml' -o -name '*.yml' \))
      ;;
    vec)
      sources=(tests/fuzz/fuzz_vec_reader.cpp motion/src/word_vectors.cpp base/src/*.cpp)
      seed_find=(-name '*.vec')
      ;;
    index)
      sources=(tests/fuzz/fuzz_index_reader.cpp motion/src/dataset_index.cpp base/src/*.cpp)
      seed_find=(-name '*index*.json')
      max_len=8192
      ;;
    gltf)
      sources=(tests/fuzz/fuzz_gltf_reader.cpp interchange/src/*.cpp skeleton/src/*.cpp base/src/*.cpp)
      libs=(-lyaml-cpp -lassimp)
      seed_find=(\( -iname '*.glb' -o -iname '*.gltf' \))
      max_len=16384
      ;;
    character)
      sources=(tests/fuzz/fuzz_character_reader.cpp interchange/src/*.cpp skeleton/src/*.cpp base/src/*.cpp)
      libs=(-lyaml-cpp -lassimp)
      seed_find=(\( -iname '*.fbx' -o -iname '*.dae' \))
      max_len=32768
      # assimp runs in a child process (interchange/src/isolated_call.cpp) that inherits libFuzzer's malloc
      # hook: libFuzzer must not judge the child's allocations (assimp asks for gigabytes on some inputs),
      # and ASan makes those fail in the child (which then reports "without a result") rather than succeed.
      run_args=(-malloc_limit_mb=1000000)
      asan_options="max_allocation_size_mb=1024:allocator_may_return_null=1"
      ;;
    *)
      echo "fuzz: unknown harness '$1': expected $harness_names or all (see the usage at the top of $0)" >&2
      exit 2
      ;;
  esac
}

# --- build -------------------------------------------------------------------------------------------
# Every source is compiled once into build-fuzz/obj/ (sources are shared between harnesses), as many at
# a time as there are CPUs (or FUZZ_JOBS), then each harness is linked. An object is rebuilt when its
# source, or a header it may include (base/include for base/src, also skeleton/include for skeleton/src,
# every module's include/ for the rest, also tests/fuzz/ for the harnesses), is newer.
objdir="$out/obj"
header_dirs=(base/include skeleton/include interchange/include motion/include audio/include plugins/include metrics/include
             pipeline/include codec/include prior/include)
include_flags=()
for dir in "${header_dirs[@]}"; do include_flags+=(-I "$dir"); done
compile_flags=(-std=c++17 -O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined
               -fno-sanitize-recover=undefined "${include_flags[@]}" -I /usr/include/eigen3
               -DTINYGLTF_NO_STB_IMAGE -DTINYGLTF_NO_STB_IMAGE_WRITE -DTINYGLTF_NO_EXTERNAL_IMAGE)
link_flags=(-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)

object_of() { printf '%s/%s.o' "$objdir" "$(printf '%s' "$1" | sed 's#/#__#g')"; }

stale() {  # stale TARGET FILE...: TARGET is missing, or older than one of the files (or FUZZ_REBUILD=1)
  local target="$1"
  shift
  [ "${FUZZ_REBUILD:-0}" = 1 ] || [ ! -e "$target" ] && return 0
  [ -n "$(find "$@" -newer "$target" -print -quit 2>/dev/null)" ]
}

build_all() {
  mkdir -p "$objdir"
  local name src obj jobs failed=0 build_start build_end deps=()
  local -A seen=()
  local todo=()
  for name in "$@"; do
    configure "$name"
    for src in "${sources[@]}"; do
      [ -z "${seen[$src]:-}" ] || continue
      seen[$src]=1
      obj=$(object_of "$src")
      # base/ sources see only base headers, skeleton/ sources skeleton and base headers; the others any.
      case "$src" in
        base/*) deps=(base/include) ;;
        skeleton/*) deps=(skeleton/include base/include) ;;
        *) deps=("${header_dirs[@]}") ;;
      esac
      # Private headers beside the source (pipeline/src/section_file.hpp, tests/fuzz/fuzz_files.hpp).
      local private
      for private in "$(dirname "$src")"/*.hpp; do [ -e "$private" ] && deps+=("$private"); done
      if stale "$obj" "$src" "${deps[@]}"; then todo+=("$src"); fi
    done
  done
  build_start=$(date +%s.%N)
  if [ "${#todo[@]}" -gt 0 ]; then
    jobs="${FUZZ_JOBS:-$(nproc 2>/dev/null || echo 2)}"
    echo "fuzz: compiling ${#todo[@]} source file(s), $jobs at a time"
    local running=0
    for src in "${todo[@]}"; do
      obj=$(object_of "$src")
      ( "$CXX" "${compile_flags[@]}" -c "$src" -o "$obj.tmp" && mv "$obj.tmp" "$obj" ) &
      running=$((running + 1))
      if [ "$running" -ge "$jobs" ]; then
        wait -n || failed=1
        running=$((running - 1))
      fi
    done
    while [ "$running" -gt 0 ]; do
      wait -n || failed=1
      running=$((running - 1))
    done
    if [ "$failed" -ne 0 ]; then
      echo "fuzz: compiling failed (see the compiler's messages above)" >&2
      exit 1
    fi
  fi
  for name in "$@"; do
    configure "$name"
    local objects=()
    local -A linked=()
    for src in "${sources[@]}"; do  # a source listed twice (two globs) is linked once
      [ -z "${linked[$src]:-}" ] || continue
      linked[$src]=1
      objects+=("$(object_of "$src")")
    done
    if stale "$bin" "${objects[@]}"; then
      echo "fuzz: linking $bin"
      "$CXX" "${link_flags[@]}" "${objects[@]}" "${libs[@]}" -o "$bin.tmp"
      mv "$bin.tmp" "$bin"
    else
      echo "fuzz: $bin is up to date (FUZZ_REBUILD=1 forces a build)"
    fi
  done
  build_end=$(date +%s.%N)
  echo "fuzz: build took $(awk -v a="$build_start" -v b="$build_end" 'BEGIN { printf "%.1f", b - a }') s"
}

# --- fuzz one harness ----------------------------------------------------------------------------------
fuzz() {
  local name="$1" seconds="$2"
  configure "$name"
  rm -rf "$corpus"
  mkdir -p "$corpus" "$artifacts"
  local seeds=0 dir f
  for dir in "${seed_dirs[@]}"; do
    [ -d "$dir" ] || continue
    while IFS= read -r -d '' f; do
      # Flatten paths into unique names: data/a/b.bvh -> data__a__b.bvh
      cp "$f" "$corpus/$(printf '%s' "$f" | sed 's#/#__#g; s#^\.\.#up#')"
      seeds=$((seeds + 1))
    done < <(find "$dir" -path tests/corpus/fuzz-crashes -prune -o -type f "${seed_find[@]}" -size -"$((max_len + 1))"c -print0)
  done
  echo "fuzz: $seeds seed file(s) in $corpus"

  local dict_args=()
  [ -f "$dict" ] && dict_args=(-dict="$dict")

  # Artifacts are told apart by file time, so note the newest one before the run.
  local marker="$out/.run-start-$name"
  touch "$marker"
  echo "fuzz: running $name for $seconds s (log: $log)"
  local fuzz_start fuzz_end elapsed execs rc=0
  fuzz_start=$(date +%s.%N)
  # shellcheck disable=SC2086  # FUZZ_ARGS is a list of flags on purpose
  ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}$asan_options" "$bin" "$corpus" ${dict_args[@]+"${dict_args[@]}"} \
    -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 ${run_args[@]+"${run_args[@]}"} \
    -print_final_stats=1 -artifact_prefix="$prefix" ${FUZZ_ARGS:-} 2>&1 | tee "$log" || rc=$?
  fuzz_end=$(date +%s.%N)
  elapsed=$(awk -v a="$fuzz_start" -v b="$fuzz_end" 'BEGIN { printf "%.0f", b - a }')

  execs=$(sed -n 's/^stat::number_of_executed_units: *\([0-9][0-9]*\).*/\1/p' "$log" | tail -n 1)
  # -fork=N prints no final stats: take its last progress line ("#123456: cov: ...").
  [ -n "$execs" ] || execs=$(sed -n 's/^#\([0-9][0-9]*\): cov:.*/\1/p' "$log" | tail -n 1)
  execs="${execs:-unknown}"

  local found
  found=$(find "$artifacts" -type f -newer "$marker" | sort)
  # With FUZZ_ARGS='-fork=1 -ignore_crashes=1' libFuzzer goes on after a crash and exits 0: a saved
  # input still means a crash.
  local how="libFuzzer exited with code $rc"
  if [ "$rc" -eq 0 ] && [ -n "$found" ]; then rc=1; how="libFuzzer went on after crashes (-ignore_crashes)"; fi
  if [ "$rc" -ne 0 ]; then
    echo "fuzz: $name: $how after $execs executions in $elapsed s" >&2
    if [ -n "$found" ]; then
      echo "fuzz: saved input(s) (replay with: scripts/fuzz.sh --repro $name FILE):" >&2
      while IFS= read -r f; do echo "  $f"; done <<<"$found" >&2
    fi
    rm -f "$marker"
    exit "$rc"
  fi
  rm -f "$marker"
  echo "fuzz: $execs executions in $elapsed s, no crash"
}

harnesses_for() {
  case " $all_harnesses all " in
    *" $1 "*) ;;
    *) echo "fuzz: unknown harness '$1': expected $harness_names or all (see the usage at the top of $0)" >&2; exit 2 ;;
  esac
  if [ "$1" = all ]; then echo "$all_harnesses"; else echo "$1"; fi
}

# --- reproduce -----------------------------------------------------------------------------------------
if [ "${1:-}" = "--repro" ]; then
  shift
  which=all
  case " $all_harnesses all " in *" ${1:-none} "*) which="$1"; shift ;; esac
  [ "$#" -gt 0 ] || { echo "fuzz: --repro needs at least one input file" >&2; exit 2; }
  list=$(harnesses_for "$which")
  status=0
  build_all $list
  for name in $list; do
    configure "$name"
    echo "fuzz: replaying on $bin"
    ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}$asan_options" "$bin" ${run_args[@]+"${run_args[@]}"} "$@" || status=$?
    [ "$status" -eq 0 ] || exit "$status"
  done
  exit 0
fi

seconds="${1:-60}"
case "$seconds" in
  '' | *[!0-9]*) echo "fuzz: SECONDS must be a whole number, got '$seconds' (see the usage at the top of $0)" >&2; exit 2 ;;
esac
list=$(harnesses_for "${2:-all}")
count=$(wc -w <<<"$list")
share=$(( (seconds + count - 1) / count ))

build_all $list
for name in $list; do
  [ "$count" -gt 1 ] && echo "fuzz: == $name harness"
  fuzz "$name" "$share"
done
