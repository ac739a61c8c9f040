#!/usr/bin/env bash
# Configures (once) and builds tdvio in Release into ${TDVIO_BUILD_DIR:-build}.
#   scripts/build.sh                    everything: library, programs, tests, benchmarks
#   scripts/build.sh TARGET...          only these targets and what they need
#                                       (scripts/demo.sh: tdvio_replay tdvio_eval)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${TDVIO_BUILD_DIR:-$here/build}"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  cmake -S "$here" -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release
fi
targets=()
if [ $# -gt 0 ]; then targets=(--target "$@"); fi
cmake --build "$build_dir" -j "$(nproc)" "${targets[@]}"
