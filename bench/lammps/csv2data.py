#!/usr/bin/env python3
"""Convert a `grains export` CSV into a LAMMPS data file (atom_style sphere, 2D) for the
side-by-side benchmark. Type 1 = mobile grains, type 2 = fixed base disks.
usage: csv2data.py particles.csv length out.data"""
import csv, math, sys

src, length, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
rows = list(csv.DictReader(open(src)))
ys = [float(r["y"]) for r in rows]
density = 4.0 / math.pi
with open(out, "w") as f:
    f.write("grains export\n\n%d atoms\n2 atom types\n\n" % len(rows))
    f.write("0 %.17g xlo xhi\n%.17g %.17g ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n"
            % (length, min(ys) - 5.0, max(ys) + 200.0))
    for k, r in enumerate(rows):
        rad = float(r["radius"])
        # LAMMPS "sphere" data files take a 3D density; choose it so mass = (4/pi) * pi r^2.
        mass = density * math.pi * rad * rad
        rho3 = mass / (4.0 / 3.0 * math.pi * rad ** 3)
        x = float(r["x"]) % length
        f.write("%d %d %.17g %.17g %.17g %.17g 0\n" % (k + 1, 2 if r["fixed"] == "1" else 1, 2 * rad, rho3, x, float(r["y"])))
    f.write("\nVelocities\n\n")
    for k, r in enumerate(rows):
        f.write("%d %s %s 0 0 0 %s\n" % (k + 1, r["vx"], r["vy"], r["omega"]))
