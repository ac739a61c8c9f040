#!/usr/bin/env bash
# The LCM node end to end over loopback, with the stock LCM tools: a tcpq hub (LCM's Java
# TCPService), tdvio_lcm_node, lcm-logger recording everything, and lcm-logplayer playing a
# log that tdvio_to_lcmlog made; then the live td (the last estimate the logger recorded)
# beside the offline replay's (tdvio_replay on the same data). Never udpm:// multicast.
#
#   scripts/lcm_demo.sh                    features of data/euroc_imu_april, map mode (board)
#   scripts/lcm_demo.sh --rendered         images of a rendered sequence (tdvio_sim --render,
#                                          lm-room 8 s), KLT + MSCKF
#   options: --speed S (lcm-logplayer -s, default 2), --port P (default: a free one),
#            --out DIR (default out/lcm_demo), --corrupt F, --imu-gaps, --imu-bursts
#            (robustness: the log damaged by tdvio_to_lcmlog), --lossless (with --rendered:
#            config/lcm_lossless.yaml, block instead of dropping images)
# Every process it starts, it stops (also on failure or Ctrl-C).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${TDVIO_BUILD_DIR:-$here/build}"
case_name=april speed=2 port="" out="$here/out/lcm_demo" damage=() lossless=0
while [ $# -gt 0 ]; do
  case "$1" in
    --rendered) case_name=rendered ;;
    --lossless) lossless=1 ;;
    --speed) speed="$2"; shift ;;
    --port) port="$2"; shift ;;
    --out) out="$2"; shift ;;
    --corrupt) damage+=(--corrupt "$2"); shift ;;
    --imu-gaps) damage+=(--imu-gap-period-s 10 --imu-gap-s 0.1) ;;
    --imu-bursts) damage+=(--imu-burst-period-s 3 --imu-burst-samples 20) ;;
    *) echo "lcm_demo.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
  shift
done
if [ ! -x "$build_dir/tdvio_lcm_node" ] || [ "${TDVIO_DEMO_BUILD:-1}" = 1 ]; then
  "$here/scripts/build.sh" tdvio_lcm_node tdvio_to_lcmlog tdvio_lcmlog_summary tdvio_replay tdvio_sim >/dev/null
fi
mkdir -p "$out"
if [ -z "$port" ]; then
  port="$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
fi
url="tcpq://127.0.0.1:$port"

pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
}
trap cleanup EXIT
trap 'exit 130' INT TERM
# Waits until `file` has a line matching `pattern` (at most `seconds`).
wait_for_line() {
  local file="$1" pattern="$2" seconds="$3" i
  for ((i = 0; i < seconds * 10; ++i)); do
    grep -q "$pattern" "$file" 2>/dev/null && return 0
    sleep 0.1
  done
  echo "lcm_demo.sh: timed out waiting for '$pattern' in $file" >&2
  return 1
}

if [ "$case_name" = april ]; then
  data="$here/data/euroc_imu_april"
  run_args=(--camchain "$data/initial-camchain-imucam.yaml" --imu "$data/imu.yaml"
            --config "$here/config/map_board.yaml" --mode map --landmark-frame board)
  "$build_dir/tdvio_to_lcmlog" --dataset "$data" --features --out "$out/input.lcmlog" "${damage[@]}" | sed 's/^/[lcm_demo] /'
  node_args=("${run_args[@]}" --landmarks "$data/landmarks.csv")
  replay_args=("${run_args[@]}" --dataset "$data")
else
  data="$out/rendered"
  if [ ! -f "$data/truth.yaml" ]; then
    printf "scenario: lm-room\nduration_s: 8\n" > "$out/room8.yaml"
    "$build_dir/tdvio_sim" --config "$out/room8.yaml" --seed 2 --td-ms 15 --render --out "$data" >/dev/null
  fi
  run_args=(--camchain "$here/config/camchains/euroc_v1_01_1deg_2cm.yaml" --imu "$data/imu.yaml"
            --mode msckf --init groundtruth)
  "$build_dir/tdvio_to_lcmlog" --dataset "$data" --images --out "$out/input.lcmlog" "${damage[@]}" | sed 's/^/[lcm_demo] /'
  node_args=("${run_args[@]}" --groundtruth "$data")
  if [ "$lossless" = 1 ]; then node_args+=(--config "$here/config/lcm_lossless.yaml"); fi
  replay_args=("${run_args[@]}" --dataset "$data")
fi

echo "[lcm_demo] offline replay"
"$build_dir/tdvio_replay" "${replay_args[@]}" --quiet --out "$out/replay" > "$out/replay.log" 2>&1 || true
offline_td_ms="$(/usr/bin/python3 -c "import json,sys; print('%.4f' % (1e3 * json.load(open(sys.argv[1]))['td_s']))" "$out/replay/summary.json")"

echo "[lcm_demo] hub on $url"
java -cp /usr/share/java/lcm.jar lcm.lcm.TCPService "$port" > "$out/hub.log" 2>&1 &
pids+=($!)
for ((i = 0; i < 100; ++i)); do
  (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null && break
  sleep 0.1
done
lcm-logger --lcm-url="$url" -f "$out/recorded.lcmlog" > "$out/logger.log" 2>&1 &
logger_pid=$!
pids+=($logger_pid)
"$build_dir/tdvio_lcm_node" --lcm-url "$url" "${node_args[@]}" \
  --calibration-out "$out/calibration.yaml" > "$out/node.log" 2>&1 &
node_pid=$!
pids+=($node_pid)
wait_for_line "$out/node.log" "^ready" 60
sleep 0.5  # the logger's subscription reaches the hub
echo "[lcm_demo] lcm-logplayer -s $speed (node output: $out/node.log)"
lcm-logplayer --lcm-url="$url" -s "$speed" "$out/input.lcmlog" > "$out/player.log" 2>&1
sleep 2  # the last frames through the filter
kill -INT "$node_pid"
wait "$node_pid" || echo "[lcm_demo] node exit code $?"
sleep 0.5
kill -INT "$logger_pid"
wait "$logger_pid" || true

"$build_dir/tdvio_lcmlog_summary" --log "$out/recorded.lcmlog" --json "$out/recorded.json" | sed 's/^/[lcm_demo] /'
grep -E "^lcm:|frames dropped|final td" "$out/node.log" | sed 's/^/[lcm_demo] node: /'
live_td_ms="$(/usr/bin/python3 -c "import json,sys; print('%.4f' % (1e3 * json.load(open(sys.argv[1]))['td_s']))" "$out/recorded.json")"
echo "[lcm_demo] td: live (recorded by lcm-logger) $live_td_ms ms, offline replay $offline_td_ms ms"
