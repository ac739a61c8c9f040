#!/usr/bin/env bash
# Fresh machine to green tests: installs dependencies, builds (Release), runs ctest.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/install_deps.sh"
"$here/scripts/build.sh"
build_dir="${TDVIO_BUILD_DIR:-$here/build}"
cd "$build_dir"
# A test whose ../shared/data is missing fails here instead of skipping
# (tests/test_support/shared_data.h).
export TDVIO_REQUIRE_DATA=1
# The whole suite (every label: unit, integration, slow); each test's TIMEOUT is that of its
# label (tests/CMakeLists.txt, "Labels and timeouts").
ctest --output-on-failure -j "$(nproc)"
