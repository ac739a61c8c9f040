#!/usr/bin/python3
"""Write a copy of an EuRoC imu0/data.csv with every column (rates and accelerations)
smoothed by a centred moving average of N samples (zero phase: no delay); the first and
last N/2 samples are dropped. A crude stand-in for the limited bandwidth of a
continuous-time spline (Kalibr's) in docs/RESULTS.md sec. 13; evaluation tool, not part of
the estimator.

usage: smooth_imu.py IN_CSV OUT_CSV N   (N odd, >= 1)
"""
import sys

import numpy as np


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, dst, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    if n < 1 or n % 2 == 0:
        sys.exit('N must be odd and >= 1')
    with open(src) as f:
        lines = [l.rstrip('\n') for l in f if l.strip()]
    header = [l for l in lines if l.startswith('#')]
    rows = [l.split(',') for l in lines if not l.startswith('#')]
    if len(rows) <= n or any(len(r) != 7 for r in rows):
        sys.exit(f'{src}: expected more than N lines of 7 fields')
    values = np.array([[float(x) for x in r[1:]] for r in rows])
    kernel = np.ones(n) / n
    smooth = np.column_stack([np.convolve(values[:, c], kernel, mode='same') for c in range(6)])
    half = n // 2
    with open(dst, 'w') as f:
        for h in header:
            f.write(h + '\n')
        for i in range(half, len(rows) - half):
            f.write(','.join([rows[i][0]] + ['%.9g' % v for v in smooth[i]]) + '\n')


if __name__ == '__main__':
    main()
