#!/usr/bin/env python3
"""When the steady criterion would have let a run average, from its series.csv.

The criterion of `grains run --until-steady` (engine cg::steady), applied after the fact to the
rows of `--series-every` (time, kinetic_energy, mean_vx, mean_vy): consecutive windows of W
time units from the first row; at each window end after the minimum settle, steady when, for
both the kinetic energy and the mean speed |<v>|, the last K window means lie within TOL
(relative) of their mean and the first and last differ by less than TOL. The engine samples
every step's stride instead of every row, so the window means differ slightly; this is how
docs/history.md's "steady at" columns of the flowing starts were computed.

Usage: scripts/steady-at.py SERIES.csv [MIN_SETTLE] [WINDOW] [WINDOWS] [TOLERANCE]
Prints `steady_at T mean_speed V` (or `not_steady_by T mean_speed V`).
"""
import csv
import math
import sys


def steady_at(path, min_settle=300.0, window=50.0, windows=3, tol=0.03):
    rows = list(csv.DictReader(open(path)))
    start = float(rows[0]["time"])
    end = start + window
    speed_means, energy_means, speeds, energies = [], [], [], []
    for r in rows:
        t = float(r["time"])
        if t >= end - 1e-9:
            if speeds:
                speed_means.append(sum(speeds) / len(speeds))
                energy_means.append(sum(energies) / len(energies))
            speeds, energies = [], []
            if end - start >= min_settle - 1e-9 and len(speed_means) >= windows:
                if all(flat(h[-windows:], tol) for h in (speed_means, energy_means)):
                    return True, end - start, speed_means[-1]
            end += window
        speeds.append(math.hypot(float(r["mean_vx"]), float(r["mean_vy"])))
        energies.append(float(r["kinetic_energy"]))
    last = speed_means[-1] if speed_means else float("nan")
    return False, float(rows[-1]["time"]) - start, last


def flat(means, tol):
    m = sum(means) / len(means)
    return all(abs(x - m) <= tol * abs(m) for x in means) and abs(means[-1] - means[0]) <= tol * abs(m)


if __name__ == "__main__":
    a = sys.argv[1:]
    if not a:
        sys.exit(__doc__)
    opt = lambda i, default, kind=float: kind(a[i]) if len(a) > i else default
    ok, t, v = steady_at(a[0], opt(1, 300.0), opt(2, 50.0), opt(3, 3, int), opt(4, 0.03))
    print(f"{'steady_at' if ok else 'not_steady_by'} {t:.0f} mean_speed {v:.3f}")
