#!/usr/bin/env bash
# The main job on a fresh machine: installs dependencies, builds (Release) and calibrates the
# camera-IMU time offset and extrinsics on the real EuRoC AprilGrid recording in data/.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/install_deps.sh"
"$here/scripts/build.sh"
build_dir="${TDVIO_BUILD_DIR:-$here/build}"
data="$here/data/euroc_imu_april"
out="${TDVIO_DEMO_OUT:-$here/out/demo}"
mkdir -p "$out"
"$build_dir/tdvio_replay" \
  --dataset "$data" \
  --camchain "$data/initial-camchain-imucam.yaml" \
  --imu "$data/imu.yaml" \
  --config "$here/config/map_board.yaml" \
  --mode map --landmark-frame board --init static \
  --out "$out" "$@"
echo "[demo] reference (published Kalibr result, for comparison): $data/reference-camchain-imucam.yaml"
echo "[demo] outputs in $out"
