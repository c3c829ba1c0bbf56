#!/usr/bin/env python3
"""Silo discharge rates from `grains run --scene silo --series-every ...` series.csv files and a
2D Beverloo fit W = C (D - k)^(3/2) (grains per unit time; k in d).
usage: scripts/beverloo.py T_START DIR_D10 DIR_D15 ...   (orifice read from each manifest)"""
import csv, json, sys

t0 = float(sys.argv[1])
points = []
for d in sys.argv[2:]:
    spec = json.load(open(f"{d}/manifest.json"))["spec"]
    D = spec["silo"]["orifice"]
    rows = [r for r in csv.DictReader(open(f"{d}/series.csv")) if float(r["time"]) >= t0]
    t = [float(r["time"]) for r in rows]
    n = [float(r["discharged"]) for r in rows]
    k = len(t)
    mt, mn = sum(t) / k, sum(n) / k
    slope = sum((a - mt) * (b - mn) for a, b in zip(t, n)) / sum((a - mt) ** 2 for a in t)
    # Standard error of the slope from the residuals (serially correlated: a lower bound).
    res = [b - (mn + slope * (a - mt)) for a, b in zip(t, n)]
    se = (sum(r * r for r in res) / (k - 2) / sum((a - mt) ** 2 for a in t)) ** 0.5
    points.append((D, slope, se, t[0], t[-1]))
best = None
for i in range(0, 601):
    kk = i * 0.01
    if any(D - kk <= 0 for D, *_ in points):
        continue
    x = [(D - kk) ** 1.5 for D, *_ in points]
    y = [w for _, w, *_ in points]
    C = sum(a * b for a, b in zip(x, y)) / sum(a * a for a in x)
    sse = sum((b - C * a) ** 2 for a, b in zip(x, y))
    if best is None or sse < best[0]:
        best = (sse, kk, C)
print("D_o  rate(grains/time)  +-  window")
for D, w, se, a, b in points:
    print(f"{D:4.0f}  {w:10.2f}  {se:6.2f}  t in [{a:.0f}, {b:.0f}]")
sse, k, C = best
print(f"Beverloo fit W = C (D_o - k d)^1.5: k = {k:.2f} d, C = {C:.4f} grains/(time d^1.5)")
