#!/usr/bin/python3
"""Write a copy of an EuRoC imu0/data.csv whose accelerometer columns are resampled at
t + delta (linear interpolation), the gyro columns untouched: an accelerometer whose
readings lead the gyro's by delta. Samples whose t + delta falls outside the recording are
dropped. Evaluation tool (docs/RESULTS.md sec. 10.2), not part of the estimator.

usage: shift_accelerometer.py IN_CSV OUT_CSV DELTA_MS
"""
import sys

import numpy as np


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, dst, delta_ms = sys.argv[1], sys.argv[2], float(sys.argv[3])
    with open(src) as f:
        lines = [l.rstrip('\n') for l in f if l.strip()]
    header = [l for l in lines if l.startswith('#')]
    rows = [l.split(',') for l in lines if not l.startswith('#')]
    if not rows or any(len(r) != 7 for r in rows):
        sys.exit(f'{src}: expected 7 fields per line (t_ns, 3 rates, 3 accelerations)')
    stamps = [r[0] for r in rows]
    t = (np.array([int(s) for s in stamps], dtype=np.int64) - int(stamps[0])) * 1e-9
    if np.any(np.diff(t) <= 0):
        sys.exit(f'{src}: stamps not strictly increasing')
    values = np.array([[float(x) for x in r[1:]] for r in rows])
    ts = t + delta_ms * 1e-3
    keep = (ts >= t[0]) & (ts <= t[-1])
    acc = np.column_stack([np.interp(ts, t, values[:, c]) for c in range(3, 6)])
    with open(dst, 'w') as f:
        for h in header:
            f.write(h + '\n')
        for i in np.nonzero(keep)[0]:
            f.write(','.join([stamps[i]] + ['%.9g' % v for v in values[i, :3]] +
                             ['%.9g' % v for v in acc[i]]) + '\n')


if __name__ == '__main__':
    main()
