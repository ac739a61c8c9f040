#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer build and run of the test suite.
#   scripts/asan.sh                 the whole suite (every label), in build-asan/
#   scripts/asan.sh TARGET...       only these test executables (e.g. test_pipeline_replay)
# TDVIO_ASAN_BUILD_DIR overrides the build folder, TDVIO_JOBS the parallel jobs. Any report
# fails the run (halt_on_error=1; UBSan: -fno-sanitize-recover).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${TDVIO_ASAN_BUILD_DIR:-$here/build-asan}"
jobs="${TDVIO_JOBS:-$(nproc)}"
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -O1"
cmake -S "$here" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" -DTDVIO_BUILD_BENCHMARKS=OFF
export ASAN_OPTIONS="halt_on_error=1 detect_leaks=1 ${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1 print_stacktrace=1 ${UBSAN_OPTIONS:-}"
if [ "$#" -gt 0 ]; then
  ninja -C "$build_dir" -j "$jobs" "$@"
  for t in "$@"; do
    echo "== $t"
    "$build_dir/tests/$t"
  done
else
  ninja -C "$build_dir" -j "$jobs"
  cd "$build_dir"
  ctest --output-on-failure -j "$jobs"
fi
