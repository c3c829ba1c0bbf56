#!/usr/bin/env python3
"""Bulk averages of the plane-shear sweep (docs/plane-shear.md).

usage: analyse.py SWEEPDIR OUT.csv FIT_FIELDS.csv

For each run SWEEPDIR/vV/fields/fields.csv (1 d bins in y, one column): the occupied cells are
those with phi above half its largest value; the bulk drops the 4 outermost occupied cells on each
side (4 d clear of each wall). Bulk values are plain means over the bulk cells; their errors are
the mean of the cells' time-block errors (conservative: neighbouring cells are correlated, so no
1/sqrt(cells)). mu = -sigma_xy / sigma_yy (compressive stress positive, so sigma_xy < 0 here),
I = gamma_dot d / sqrt(sigma_yy / rho_p) with rho_p = 4/pi (a grain of diameter d has mass 1).
FIT_FIELDS.csv holds the same points in the layout of `grains fields` so that `grains fit` fits
mu(I) = mu_s + (mu_2 - mu_s) / (1 + I_0 / I) to them."""
import csv, math, os, sys

RHO = 4.0 / math.pi
PRESSURE = 100.0
TRIM = 4


def bulk(path):
    rows = list(csv.DictReader(open(path)))
    phi = [float(r["phi"]) for r in rows]
    top = max(phi)
    occupied = [k for k, p in enumerate(phi) if p > 0.5 * top]
    lo, hi = occupied[0] + TRIM, occupied[-1] - TRIM
    cells = [rows[k] for k in range(lo, hi + 1)]
    def mean(key):
        return sum(float(c[key]) for c in cells) / len(cells)
    out = {k: mean(k) for k in ["phi", "sxy", "syy", "gamma_dot"]}
    err = {k: mean(k + "_err") for k in ["phi", "sxy", "syy", "gamma_dot"]}
    out["cells"] = len(cells)
    out["y_range"] = (float(cells[0]["y"]), float(cells[-1]["y"]))
    return out, err


def main():
    sweep, out_csv, fit_csv = sys.argv[1:4]
    runs = sorted(
        (float(d[1:]), d) for d in os.listdir(sweep)
        if d.startswith("v") and os.path.isdir(os.path.join(sweep, d))
    )
    lines = []
    for v, d in runs:
        path = os.path.join(sweep, d, "fields", "fields.csv")
        if not os.path.exists(path):
            continue
        b, e = bulk(path)
        mu = -b["sxy"] / b["syy"]
        mu_err = abs(mu) * math.hypot(e["sxy"] / b["sxy"], e["syy"] / b["syy"])
        scale = math.sqrt(b["syy"] / RHO)
        i = b["gamma_dot"] / scale
        i_err = i * math.hypot(e["gamma_dot"] / b["gamma_dot"], 0.5 * e["syy"] / b["syy"])
        lines.append((v, b["gamma_dot"], i, i_err, mu, mu_err, b["phi"], e["phi"], b["syy"], PRESSURE))
        print(f"V={v}: bulk y {b['y_range']} ({b['cells']} cells) I={i:.4g}±{i_err:.2g} "
              f"mu={mu:.4f}±{mu_err:.4f} phi={b['phi']:.4f}±{e['phi']:.4f} "
              f"syy={b['syy']:.3f}±{e['syy']:.3f} ({100 * (b['syy'] / PRESSURE - 1):+.2f} %)")
    with open(out_csv, "w") as f:
        f.write("shear_speed,gamma_dot,I,I_err,mu,mu_err,phi,phi_err,sigma_yy,pressure_set\n")
        for r in lines:
            f.write(",".join(f"{x:.6g}" for x in r) + "\n")
    with open(fit_csv, "w") as f:
        f.write("keep,inertial,inertial_err,mu,mu_err,phi,phi_err\n")
        for r in lines:
            f.write(f"1,{r[2]!r},{r[3]!r},{r[4]!r},{r[5]!r},{r[6]!r},{r[7]!r}\n")


main()
