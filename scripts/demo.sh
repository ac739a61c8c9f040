#!/usr/bin/env bash
# The main job on a fresh machine: installs dependencies, builds (Release) and calibrates the
# camera-IMU time offset and extrinsics on the real EuRoC AprilGrid recording in data/.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/install_deps.sh"
"$here/scripts/build.sh" tdvio_replay tdvio_eval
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
# Plots: td with its 3-sigma envelope, and the extrinsics against the published calibration.
/usr/bin/python3 "$here/tools/plot_run.py" "$out" --reference "$data/reference-camchain-imucam.yaml"
"$build_dir/tdvio_eval" --calibration "$out/calibration.yaml" \
  --truth "$data/reference-camchain-imucam.yaml" | sed 's/^/[demo] vs the published calibration: /'
echo "[demo] reference (published Kalibr result, for comparison): $data/reference-camchain-imucam.yaml"
echo "[demo] outputs in $out"
