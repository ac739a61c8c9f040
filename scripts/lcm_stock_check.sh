#!/usr/bin/env bash
# The stock-tool checks of issue 17 over tcpq:// on loopback (docs/RESULTS.md, section 11):
# 2,000 messages (IMU-sized: 64 bytes; and 1.5 kB) published at 1 kHz through LCM's Java hub
# (TCPService), by lcm-logplayer from a log and by tdvio_lcm_burst, recorded by lcm-logger,
# counted; the log played with -s 2.0; and a publisher that destroys its lcm_t right after
# a burst of 20 (tdvio_lcm_burst --no-flush) against one that flushes first. Writes a JSON line per run to OUT (default
# docs/results/lcm/stock_tools.jsonl). Every process it starts, it stops.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$here/docs/results/lcm/stock_tools.jsonl}"
work="$(mktemp -d)"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
tool="/usr/bin/python3 $here/tools/lcm_burst_log.py"
port="$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
url="tcpq://127.0.0.1:$port"
java -cp /usr/share/java/lcm.jar lcm.lcm.TCPService "$port" > "$work/hub.log" 2>&1 &
pids+=($!)
for ((i = 0; i < 100; ++i)); do
  (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null && break
  sleep 0.1
done
mkdir -p "$(dirname "$out")"
: > "$out"
# record NAME COUNT BYTES COMMAND...: lcm-logger records while COMMAND publishes.
record() {
  local name="$1" count="$2" bytes="$3"
  shift 3
  lcm-logger --lcm-url="$url" -f "$work/$name.rec" > "$work/$name.logger" 2>&1 &
  local logger=$!
  pids+=($logger)
  sleep 1  # the logger's subscription reaches the hub
  local said
  said="$("$@" 2>&1 | tail -1)"
  sleep 1
  kill -INT "$logger"
  wait "$logger" || true
  local counted
  counted="$($tool --count-log "$work/$name.rec")"
  echo "{\"run\": \"$name\", \"sent\": $count, \"bytes\": $bytes, \"publisher\": \"$1\", \"publisher_said\": \"${said//\"/\'}\", \"recorded\": $counted}" | tee -a "$out"
}
burst="${TDVIO_BUILD_DIR:-$here/build}/tdvio_lcm_burst"
# run NAME COUNT BYTES SPEED
run() {
  local name="$1" count="$2" bytes="$3" speed="$4"
  $tool --out "$work/$name.lcmlog" --count "$count" --rate-hz 1000 --bytes "$bytes"
  lcm-logger --lcm-url="$url" -f "$work/$name.rec" > "$work/$name.logger" 2>&1 &
  local logger=$!
  pids+=($logger)
  sleep 1  # the logger's subscription reaches the hub
  lcm-logplayer --lcm-url="$url" -s "$speed" "$work/$name.lcmlog" > /dev/null 2>&1
  sleep 1
  kill -INT "$logger"
  wait "$logger" || true
  local counted
  counted="$($tool --count-log "$work/$name.rec")"
  echo "{\"run\": \"$name\", \"sent\": $count, \"bytes\": $bytes, \"rate_hz\": 1000, \"speed\": $speed, \"recorded\": $counted}" | tee -a "$out"
}
run imu_sized_1x 2000 64 1.0
run kb15_1x 2000 1500 1.0
run imu_sized_s2 2000 64 2.0
run kb15_s2 2000 1500 2.0
for k in 1 2 3; do run logplayer_exit_after_20_try$k 20 64 1.0; done
record burst_imu_sized_1khz 2000 64 "$burst" --lcm-url "$url" --count 2000 --bytes 64 --rate-hz 1000
record burst_kb15_1khz 2000 1500 "$burst" --lcm-url "$url" --count 2000 --bytes 1500 --rate-hz 1000
for k in 1 2 3; do
  record burst20_no_flush_try$k 20 64 "$burst" --lcm-url "$url" --count 20 --bytes 64 --no-flush
  record burst20_flush_try$k 20 64 "$burst" --lcm-url "$url" --count 20 --bytes 64
done
record burst2000_no_flush 2000 1500 "$burst" --lcm-url "$url" --count 2000 --bytes 1500 --no-flush
record burst2000_flush 2000 1500 "$burst" --lcm-url "$url" --count 2000 --bytes 1500
