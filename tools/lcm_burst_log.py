#!/usr/bin/env python3
"""Writes an LCM log of COUNT events on CHANNEL, RATE_HZ apart, each BYTES of payload (a
counter in the first 8 bytes), for the stock-tool checks of docs/RESULTS.md section 11:
lcm-logplayer plays it through a tcpq hub and lcm-logger records what arrives; --count-log
counts the events per channel of a recorded log (and checks the counters are all there).

  tools/lcm_burst_log.py --out burst.lcmlog --count 2000 --rate-hz 1000 --bytes 64
  tools/lcm_burst_log.py --count-log recorded.lcmlog --channel BURST

The LCM log format (lcm/eventlog.c): per event, the sync word 0xEDA1DA01, int64 event
number, int64 timestamp [us], int32 channel length, int32 data length, channel, data; all
big-endian.
"""
import argparse
import json
import struct
import sys

SYNC = 0xEDA1DA01


def write_log(path, channel, count, rate_hz, nbytes):
    ch = channel.encode()
    with open(path, "wb") as f:
        for i in range(count):
            t_us = 1_000_000_000_000 + int(round(i * 1e6 / rate_hz))
            data = struct.pack(">q", i) + bytes(max(0, nbytes - 8))
            f.write(struct.pack(">Iqqii", SYNC, i, t_us, len(ch), len(data)))
            f.write(ch)
            f.write(data)


def count_log(path, channel):
    seen = set()
    total = 0
    with open(path, "rb") as f:
        buf = f.read()
    pos = 0
    header = struct.calcsize(">Iqqii")
    while pos + header <= len(buf):
        sync, _, _, clen, dlen = struct.unpack_from(">Iqqii", buf, pos)
        if sync != SYNC:
            raise SystemExit("%s: bad sync word at byte %d" % (path, pos))
        pos += header
        ch = buf[pos:pos + clen].decode()
        pos += clen
        data = buf[pos:pos + dlen]
        pos += dlen
        total += 1
        if ch == channel and len(data) >= 8:
            seen.add(struct.unpack_from(">q", data)[0])
    return {"events": total, "channel": channel, "received": len(seen),
            "first": min(seen) if seen else None, "last": max(seen) if seen else None}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out")
    p.add_argument("--count", type=int, default=2000)
    p.add_argument("--rate-hz", type=float, default=1000.0)
    p.add_argument("--bytes", type=int, default=64)
    p.add_argument("--channel", default="BURST")
    p.add_argument("--count-log")
    a = p.parse_args()
    if a.count_log:
        print(json.dumps(count_log(a.count_log, a.channel)))
        return 0
    if not a.out or a.count < 1 or a.rate_hz <= 0 or a.bytes < 8:
        p.error("--out FILE, --count >= 1, --rate-hz > 0, --bytes >= 8")
    write_log(a.out, a.channel, a.count, a.rate_hz, a.bytes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
