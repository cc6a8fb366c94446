#!/usr/bin/env bash
# Installs the build in BUILD_DIR to a temporary prefix, builds tests/install/consumer against it with
# find_package(bvhtok), and runs it on a BVH file; then builds the example codec plugin the same way and
# loads it with the installed bvhtok. Usage: check_install.sh BUILD_DIR SOURCE_DIR BVH_FILE
set -euo pipefail
build=$1 source=$2 bvh=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
test -x "$work/prefix/bin/bvhtok" || { echo "bvhtok binary not installed"; exit 1; }
test -f "$work/prefix/include/bvhtok/skeleton/bvh_reader.hpp" || { echo "headers not installed"; exit 1; }
cmake -S "$source/tests/install/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_CXX_FLAGS="${CONSUMER_CXX_FLAGS:-}" > "$work/configure.log" || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/consumer" > "$work/build.log" || { cat "$work/build.log"; exit 1; }
out=$("$work/consumer/consumer" "$bvh")
echo "$out"
[ "$out" = "joints=57 frames=200 half=100" ] || { echo "unexpected output: $out"; exit 1; }
"$work/prefix/bin/bvhtok" --version
# The example codec plugin, built as its own project against the installed package, loads in bvhtok.
cmake -S "$source/plugins/examples/kmeans_codec" -B "$work/plugin" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_CXX_FLAGS="${CONSUMER_CXX_FLAGS:-}" > "$work/plugin-configure.log" || { cat "$work/plugin-configure.log"; exit 1; }
cmake --build "$work/plugin" > "$work/plugin-build.log" || { cat "$work/plugin-build.log"; exit 1; }
# A plugin links the plugin interface only: no pipeline, metrics, motion, audio, libsndfile or soxr.
link_line=$(cat "$work/plugin/CMakeFiles/bvhtok_kmeans_codec.dir/link.txt")
if echo "$link_line" | grep -qE 'pipeline|metrics|motion|audio|sndfile|soxr'; then
  echo "the example plugin links more than the plugin interface: $link_line"; exit 1
fi
echo "$link_line" | grep -q 'libbvhtok_plugins' || { echo "the example plugin does not link bvhtok::plugins: $link_line"; exit 1; }
listing=$("$work/prefix/bin/bvhtok" plugins --plugin "$work/plugin/libbvhtok_kmeans_codec.so")
echo "$listing"
echo "$listing" | grep -q "kmeans .*example plugin" || { echo "the example plugin was not listed"; exit 1; }
listing=$(BVHTOK_PLUGIN_PATH="$work/plugin" "$work/prefix/bin/bvhtok" plugins)
echo "$listing" | grep -q "from $work/plugin/libbvhtok_kmeans_codec.so" || { echo "BVHTOK_PLUGIN_PATH was not searched"; exit 1; }
