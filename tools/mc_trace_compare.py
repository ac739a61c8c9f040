#!/usr/bin/python3
"""Paired comparison of two tdvio_montecarlo trace folders (--trace-dir) over the same trials.

usage: mc_trace_compare.py DIR_A DIR_B [COLUMN]   (COLUMN default nees_extrinsics)

Per trial (trial_<i>.csv present in both and run to the end, t_s > 88 s for lm-room's 90 s),
the mean of COLUMN over the second half (t_s >= 45 s); prints the means of A and B over the
common trials and the mean difference B - A with its standard error. Trials of one seed share
their simulations, so the difference resolves far smaller effects than the two means do.
"""
import csv
import glob
import math
import sys


def per_trial(folder, column, t_half=45.0, t_end=88.0):
    out = {}
    for path in glob.glob(folder + '/trial_*.csv'):
        index = int(path.rsplit('_', 1)[-1].split('.')[0])
        total, n, t_max = 0.0, 0, 0.0
        with open(path) as f:
            for row in csv.DictReader(f):
                try:
                    t, v = float(row['t_s']), float(row[column])
                except (ValueError, KeyError, TypeError):
                    continue
                t_max = max(t_max, t)
                if t >= t_half and math.isfinite(v):
                    total += v
                    n += 1
        if t_max > t_end and n > 0:
            out[index] = total / n
    return out


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    column = sys.argv[3] if len(sys.argv) > 3 else 'nees_extrinsics'
    a, b = per_trial(sys.argv[1], column), per_trial(sys.argv[2], column)
    common = sorted(set(a) & set(b))
    if not common:
        sys.exit('no common trials')
    d = [b[i] - a[i] for i in common]
    mean_d = sum(d) / len(d)
    se = math.sqrt(sum((x - mean_d) ** 2 for x in d) / max(1, len(d) - 1) / len(d))
    print('%s: %d common trials: A %.3f  B %.3f  B-A %.3f +- %.3f' % (
        column, len(common), sum(a[i] for i in common) / len(common),
        sum(b[i] for i in common) / len(common), mean_d, se))


if __name__ == '__main__':
    main()
