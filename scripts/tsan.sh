#!/usr/bin/env bash
# ThreadSanitizer build of the library and the pipeline tests (the threaded code: the
# streaming estimator, the replay's worker threads, the bounded queues), then runs them.
#   scripts/tsan.sh            build in build-tsan/ (TDVIO_TSAN_BUILD_DIR) and run
# A data race or a lock-order inversion fails the run (halt_on_error=1); the suppressions
# (scripts/tsan_suppressions.txt) name third-party libraries only.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${TDVIO_TSAN_BUILD_DIR:-$here/build-tsan}"
jobs="${TDVIO_JOBS:-$(nproc)}"
cmake -S "$here" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="-fsanitize=thread -O1" -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread \
  -DCMAKE_SHARED_LINKER_FLAGS=-fsanitize=thread -DTDVIO_BUILD_APPS=OFF \
  -DTDVIO_BUILD_BENCHMARKS=OFF
targets=(test_pipeline_streaming_estimator test_pipeline_streamed_replay
         test_pipeline_bounded_queue test_pipeline_frame_preparer test_pipeline_image_prefetcher)
ninja -C "$build_dir" -j "$jobs" "${targets[@]}"
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$here/scripts/tsan_suppressions.txt ${TSAN_OPTIONS:-}"
for t in "${targets[@]}"; do
  echo "== $t"
  "$build_dir/tests/$t"
done
