#!/usr/bin/python3
"""Write a copy of a EuRoC-layout recording cut to a time window: mav0/cam0/data.csv and
features.csv keep the frames in [t0 + START_S, t0 + START_S + DURATION_S] (t0: the first
frame), mav0/imu0/data.csv the samples in that window grown by 0.2 s on each side; the
recording's yaml and landmark files are linked. For windowed runs of the tools that read a
whole recording (tdvio_calibrate; docs/RESULTS.md sec. 10.2). Evaluation tool, not part of
the estimator.

usage: cut_window.py SRC_DIR DST_DIR START_S DURATION_S
"""
import os
import sys

IMU_MARGIN_NS = 200_000_000
LINKED = ['camera-intrinsics.yaml', 'aprilgrid.yaml', 'landmarks.csv', 'imu.yaml',
          'reference-camchain-imucam.yaml', 'initial-camchain-imucam.yaml']


def stamp(line, where):
    try:
        return int(line.split(',', 1)[0])
    except ValueError:
        sys.exit(f'{where}: not a nanosecond stamp: {line.strip()[:60]}')


def cut(src, dst, lo_ns, hi_ns):
    kept = 0
    with open(src) as f, open(dst, 'w') as g:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            if line.startswith('#') or lo_ns <= stamp(line, f'{src}:{n}') <= hi_ns:
                g.write(line)
                kept += not line.startswith('#')
    return kept


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    src, dst = sys.argv[1], sys.argv[2]
    start_s, duration_s = float(sys.argv[3]), float(sys.argv[4])
    if not (start_s >= 0 and duration_s > 0):
        sys.exit('START_S must be >= 0 and DURATION_S > 0')
    frames = os.path.join(src, 'mav0', 'cam0', 'data.csv')
    with open(frames) as f:
        first = next((l for l in f if l.strip() and not l.startswith('#')), None)
    if first is None:
        sys.exit(f'{frames}: no frames')
    t0 = stamp(first, frames)
    lo, hi = t0 + int(round(start_s * 1e9)), t0 + int(round((start_s + duration_s) * 1e9))
    for sub in ('cam0', 'imu0'):
        os.makedirs(os.path.join(dst, 'mav0', sub), exist_ok=True)
    for name in LINKED:
        s, d = os.path.join(src, name), os.path.join(dst, name)
        if os.path.exists(s) and not os.path.lexists(d):
            os.symlink(os.path.abspath(s), d)
    n_frames = cut(frames, os.path.join(dst, 'mav0', 'cam0', 'data.csv'), lo, hi)
    feats = os.path.join(src, 'mav0', 'cam0', 'features.csv')
    if os.path.exists(feats):
        cut(feats, os.path.join(dst, 'mav0', 'cam0', 'features.csv'), lo, hi)
    n_imu = cut(os.path.join(src, 'mav0', 'imu0', 'data.csv'),
                os.path.join(dst, 'mav0', 'imu0', 'data.csv'), lo - IMU_MARGIN_NS, hi + IMU_MARGIN_NS)
    print(f'{dst}: {n_frames} frames, {n_imu} IMU samples, [{start_s}, {start_s + duration_s}] s')


if __name__ == '__main__':
    main()
