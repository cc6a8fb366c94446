#!/usr/bin/env bash
# The README's test command: installs what it needs, builds, and runs every test suite twice, once in
# the Release build and once built with AddressSanitizer + UndefinedBehaviorSanitizer (without the torch
# codecs: libtorch itself is not built with the sanitizers, so the torch modules are tested in Release only).
# Usage (as root on Debian 12): bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== Release build and tests"
bash scripts/setup.sh -DBVHTOK_BUILD_TESTS=ON
(cd build && ctest --output-on-failure)
echo "== ASan + UBSan build and tests"
bash scripts/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBVHTOK_SANITIZE=ON -DBVHTOK_BUILD_TESTS=ON -DBVHTOK_BUILD_BENCH=OFF \
  -DBVHTOK_WITH_TORCH=OFF
# LP_NUM_THREADS=0: Mesa's llvmpipe rasterises on the calling thread. Its worker threads made LeakSanitizer's
# stop-the-world at the exit of `bvhtok video` crash now and then ("Tracer caught signal 11", exit 134: 1 of 3
# runs of video_tests with a second job on the cores, 0 of 4 without the workers); no check of bvhtok's own
# threads is lost.
(cd build-asan && LP_NUM_THREADS=0 ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure)
