#!/usr/bin/env python3
"""Plots of a tdvio_replay output folder (Debian's numpy + matplotlib; never in the estimator).

  plot_run.py OUT_DIR [--groundtruth TUM_OR_EUROC_CSV] [--reference CAMCHAIN_YAML]

Writes into OUT_DIR:
  td.png          td with its +-3 sigma envelope over time (like Fig. 4 of Li & Mourikis)
  extrinsics.png  extrinsic rotation/translation change from the reference (or from the final
                  estimate) with +-3 sigma
  trajectory.png  estimated IMU positions, and ground truth when given
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load_csv(path):
    return np.loadtxt(path, delimiter=",", comments="#", ndmin=2)


def quat_to_rot(q):  # q = x y z w (Hamilton)
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def rot_log(R):
    c = np.clip((np.trace(R) - 1) / 2, -1, 1)
    th = np.arccos(c)
    if th < 1e-9:
        return np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2
    return th / (2 * np.sin(th)) * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def read_reference(path):
    """T_cam_imu from a Kalibr camchain (minimal parser: the 4 rows after 'T_cam_imu:')."""
    rows = []
    with open(path) as f:
        lines = f.readlines()
    for i, line in enumerate(lines):
        if line.strip().startswith("T_cam_imu:"):
            for l in lines[i + 1:i + 5]:
                rows.append([float(v) for v in l.strip().lstrip("-").strip().strip("[]").split(",")])
            break
    if len(rows) != 4:
        raise SystemExit(f"{path}: no 4x4 T_cam_imu found")
    return np.array(rows)


def read_identifiability(path):
    """The identifiability column of td.csv (a word per row), or None for older files."""
    words = []
    with open(path) as f:
        header = f.readline()
        if "identifiability" not in header:
            return None
        for line in f:
            parts = line.strip().split(",")
            if len(parts) >= 4:
                words.append(parts[3])
    return words


def plot_td(out):
    path = os.path.join(out, "td.csv")
    d = np.loadtxt(path, delimiter=",", comments="#", ndmin=2, usecols=(0, 1, 2))
    t = (d[:, 0] - d[0, 0]) * 1e-9
    td_ms, sig_ms = d[:, 1] * 1e3, d[:, 2] * 1e3
    fig, ax = plt.subplots(figsize=(8, 4))
    words = read_identifiability(path)
    if words is not None and len(words) == len(t):
        # Bands where the motion did not reveal td (weak: light, degenerate: darker).
        for status, alpha in (("weak", 0.12), ("degenerate", 0.25)):
            mask = np.array([w == status for w in words])
            if mask.any():
                ax.fill_between(t, 0, 1, where=mask, color="0.5", alpha=alpha, step="mid",
                                transform=ax.get_xaxis_transform(), label=f"td {status}")
    ax.plot(t, td_ms, "b", label="td estimate")
    ax.fill_between(t, td_ms - 3 * sig_ms, td_ms + 3 * sig_ms, color="b", alpha=0.2, label="±3σ")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("td [ms] (t_imu = t_cam + td)")
    ax.grid(True)
    ax.legend()
    ax.set_title(f"final td = {td_ms[-1]:.3f} ± {sig_ms[-1]:.3f} ms")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "td.png"), dpi=120)
    plt.close(fig)


def plot_extrinsics(out, reference):
    path = os.path.join(out, "extrinsics.csv")
    if not os.path.exists(path):
        return
    d = load_csv(path)  # t_ns, qx qy qz qw, px py pz, sr x3 [rad], sp x3 [m]
    t = (d[:, 0] - d[0, 0]) * 1e-9
    if reference is not None:
        R_ref, p_ref = reference[:3, :3], reference[:3, 3]
        label = "estimate - reference"
    else:
        R_ref, p_ref = quat_to_rot(d[-1, 1:5]), d[-1, 5:8]
        label = "estimate - final"
    drot = np.array([rot_log(quat_to_rot(q) @ R_ref.T) for q in d[:, 1:5]])
    dp = d[:, 5:8] - p_ref
    fig, axs = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, c in enumerate("rgb"):
        axs[0].plot(t, np.degrees(drot[:, i]), c, label="xyz"[i])
        axs[0].plot(t, 3 * np.degrees(d[:, 8 + i]), c + ":", lw=0.8)
        axs[0].plot(t, -3 * np.degrees(d[:, 8 + i]), c + ":", lw=0.8)
        axs[1].plot(t, 100 * dp[:, i], c, label="xyz"[i])
        axs[1].plot(t, 300 * d[:, 11 + i], c + ":", lw=0.8)
        axs[1].plot(t, -300 * d[:, 11 + i], c + ":", lw=0.8)
    axs[0].set_ylabel("rotation [deg]")
    axs[1].set_ylabel("translation [cm]")
    axs[1].set_xlabel("time [s]")
    axs[0].set_title(f"T_cam_imu: {label} (dotted: ±3σ)")
    for a in axs:
        a.grid(True)
        a.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, "extrinsics.png"), dpi=120)
    plt.close(fig)


def load_groundtruth(path):
    if path.endswith(".csv"):
        g = load_csv(path)
        return g[:, 0] * 1e-9, g[:, 1:4]
    g = np.loadtxt(path, comments="#", ndmin=2)
    return g[:, 0], g[:, 1:4]


def plot_trajectory(out, groundtruth):
    path = os.path.join(out, "trajectory_tum.txt")
    if not os.path.exists(path):
        return
    e = np.loadtxt(path, comments="#", ndmin=2)
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(e[:, 1], e[:, 2], "b", label="estimate")
    if groundtruth:
        _, p = load_groundtruth(groundtruth)
        ax.plot(p[:, 0], p[:, 1], "k--", label="ground truth")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.axis("equal")
    ax.grid(True)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, "trajectory.png"), dpi=120)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--groundtruth")
    ap.add_argument("--reference")
    a = ap.parse_args(argv)
    if not os.path.exists(os.path.join(a.out, "td.csv")):
        raise SystemExit(f"{a.out}: no td.csv (is this a tdvio_replay output folder?)")
    plot_td(a.out)
    plot_extrinsics(a.out, read_reference(a.reference) if a.reference else None)
    plot_trajectory(a.out, a.groundtruth)
    print(f"[plots] written to {a.out}")


if __name__ == "__main__":
    main(sys.argv[1:])
