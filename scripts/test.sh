#!/usr/bin/env bash
# Fresh machine to green tests: installs dependencies, builds (Release), runs ctest.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/install_deps.sh"
"$here/scripts/build.sh"
build_dir="${TDVIO_BUILD_DIR:-$here/build}"
cd "$build_dir"
ctest --output-on-failure -j "$(nproc)" --timeout 900
