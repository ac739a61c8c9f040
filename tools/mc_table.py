#!/usr/bin/python3
"""Markdown table of tdvio_montecarlo JSON files: outcomes (ok / lost / silently diverged /
failed), false alarms, detection delay, td RMSE and NEES of the ok trials.

    /usr/bin/python3 tools/mc_table.py out/mc/*.json
"""
import json
import math
import sys


def cell(v, fmt):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else fmt.format(v)


def row(path):
    with open(path) as f:
        j = json.load(f)
    true_td = j.get("true_td_ms") or [float("nan")]
    same = all(abs(t - true_td[0]) < 1e-6 for t in true_td)
    td = cell(true_td[0], "{:+.0f}") if same else "N(0, σ)"
    n = j["nees"]
    return "| {} | {} | {} | {}/{} | {} ({} rec.) | {} | {} | {} | {} | {} | {} / {} / {} |".format(
        j["scenario"], j["seed"], td, j["trials_ok"], j["trials"], j["trials_lost"],
        j["trials_recovered"], j["trials_silent_diverged"], j["trials_failed"], j["false_alarms"],
        cell(j["detection_delay_median_s"], "{:.2f}"), cell(j["rmse"]["td_ms"], "{:.3f}"),
        cell(n["imu"], "{:.2f}"), cell(n["extrinsics"], "{:.2f}"), cell(n["td"], "{:.2f}"))


def main(paths):
    if not paths:
        print(__doc__)
        return 2
    print("| scenario | seed | true td [ms] | ok | lost | silent | failed | false alarms "
          "| delay median [s] | td RMSE [ms] | NEES IMU / T_C_I / td |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for p in paths:
        print(row(p))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
