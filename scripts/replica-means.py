#!/usr/bin/env python3
"""Per-replica bulk mean v_x of ensemble parts: for each PART.acc, every block's mass-weighted
v_x over the cells whose centre lies in Y0 <= y <= Y1 (default 6-48 d, the layers' rheology
region), then their mean, standard deviation and standard error, and when each settled.
What docs/history.md's "One reference per case is not enough" quotes. Needs the grains
Python package (`pip install ./python`, docs/python.md).
    python3 scripts/replica-means.py [--y0 6 --y1 48] PART.acc [PART.acc ...]"""
import argparse
import statistics

import grains


def replica_vx(path, y0, y1):
    acc = grains.read_accumulator(path)
    grid = acc.header.grid
    nx, ny, dy, base = grid.nx, grid.ny, grid.dy, grid.y0
    rows = [iy for iy in range(ny) if y0 <= base + (iy + 0.5) * dy <= y1]
    out = []
    for b in acc.blocks:
        mass, mom = b.sums["Mass"], b.sums["MomX"]
        cells = [iy * nx + ix for iy in rows for ix in range(nx)]
        out.append((b.index, sum(mom[c] for c in cells) / sum(mass[c] for c in cells),
                    b.settled_at, b.steady))
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--y0", type=float, default=6.0)
    p.add_argument("--y1", type=float, default=48.0)
    p.add_argument("parts", nargs="+")
    a = p.parse_args()
    for path in a.parts:
        rows = replica_vx(path, a.y0, a.y1)
        vx = [r[1] for r in rows]
        for k, v, settled, steady in rows:
            print("%s replica %d: v_x %.4f, settled at %.1f, steady %s" % (path, k, v, settled, steady))
        if len(vx) > 1:
            sd = statistics.stdev(vx)
            print("%s: %d replicas, mean %.4f, sd %.4f, se %.4f"
                  % (path, len(vx), statistics.mean(vx), sd, sd / len(vx) ** 0.5))


if __name__ == "__main__":
    main()
