#!/usr/bin/env bash
# Tests cmake/check_layers.cmake on small trees made in a temporary directory: one with a module that
# includes a module above it (the check must fail and name the file and line), one that keeps the
# layering (the check must pass). Usage: check_layers_test.sh SOURCE_DIR
set -uo pipefail
source_dir=${1:-$(cd "$(dirname "$0")/.." && pwd)}
script="$source_dir/cmake/check_layers.cmake"
[ -f "$script" ] || { echo "check_layers_test: no $script"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0 failed=0
pass() { echo "check_layers_test: PASS: $1"; passed=$((passed + 1)); }
fail() { echo "check_layers_test: FAIL: $1"; [ -n "${2:-}" ] && echo "$2"; failed=$((failed + 1)); }

# A tree that keeps the layering: allowed includes, system and local includes, a commented-out include.
make_clean_tree() {
  local root=$1
  mkdir -p "$root/base/include/bvhtok/base" "$root/skeleton/src" "$root/pipeline/src" "$root/cli" \
           "$root/plugins/examples/demo" "$root/codec/src"
  printf '#pragma once\nnamespace bvhtok {}\n' > "$root/base/include/bvhtok/base/error.hpp"
  printf '#include "bvhtok/skeleton/x.hpp"\n#include "bvhtok/base/error.hpp"\n#include <vector>\n' > "$root/skeleton/src/ok.cpp"
  printf '#include "section_file.hpp"\n#include "bvhtok/plugins/codec.hpp"\n#include "bvhtok/motion/window.hpp"\n' > "$root/pipeline/src/ok.cpp"
  printf '// #include "bvhtok/codec/codecs.hpp" is what cli must never do\n#include "bvhtok/pipeline/generate.hpp"\n' > "$root/cli/main.cpp"
  printf '#include <bvhtok/plugins/registry.hpp>\n#include "bvhtok/base/error.hpp"\n' > "$root/plugins/examples/demo/demo.cpp"
  printf '#include "bvhtok/torch_support/torch_support.hpp"\n#include "networks.hpp"\n' > "$root/codec/src/ok.cpp"
}

# 1. skeleton/src/x.cpp includes a pipeline header on its line 3: the check fails and names it.
bad="$work/bad"
make_clean_tree "$bad"
printf '// a skeleton source\n#include "bvhtok/base/error.hpp"\n#include "bvhtok/pipeline/generate.hpp"\n' > "$bad/skeleton/src/x.cpp"
out=$(cmake -DSOURCE_DIR="$bad" -P "$script" 2>&1); rc=$?
if [ $rc -eq 0 ]; then
  fail "a skeleton source including pipeline/ passed the check" "$out"
elif ! grep -q 'skeleton/src/x.cpp:3: #include "bvhtok/pipeline/generate.hpp"' <<< "$out"; then
  fail "the failure does not name skeleton/src/x.cpp:3 and its include" "$out"
elif grep -qE 'ok\.cpp|main\.cpp|demo\.cpp' <<< "$out"; then
  fail "the failure also lists files that keep the layering" "$out"
else
  pass "skeleton including pipeline/ fails, naming skeleton/src/x.cpp:3"
fi

# 2. The same tree without the offending file: the check passes.
good="$work/good"
make_clean_tree "$good"
out=$(cmake -DSOURCE_DIR="$good" -P "$script" 2>&1); rc=$?
if [ $rc -ne 0 ]; then
  fail "a tree that keeps the layering failed the check" "$out"
else
  pass "a tree that keeps the layering passes"
fi

echo "check_layers_test: $passed passed, $failed failed"
[ $failed -eq 0 ]
