#!/usr/bin/env python3
"""Convert a bed CSV (x_m,y_m,z_m,radius_m) to a LIGGGHTS data file (atom_style sphere).

Usage: csv_to_liggghts.py BED.csv LX LY LZ DENSITY OUT.data

Atoms are type 1 (the walls of liggghts_bed.in are type 2, so the file declares
two atom types).  The simulation box is the bed box widened by a margin of one
largest diameter on each side (LIGGGHTS needs every atom strictly inside it;
the walls are the planes x=0, x=LX, y=0, y=LY, z=0, not the box faces).
"""
import sys


def main():
    if len(sys.argv) != 7:
        raise SystemExit(__doc__)
    bed, lx, ly, lz, rho, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), \
        float(sys.argv[5]), sys.argv[6]
    rows = []
    with open(bed) as f:
        header = f.readline().strip().split(",")
        col = {name: k for k, name in enumerate(header)}
        for line in f:
            if line.strip():
                v = line.split(",")
                rows.append([float(v[col[c]]) for c in ("x_m", "y_m", "z_m", "radius_m")])
    dmax = 2.0 * max(r[3] for r in rows)
    zmax = max(lz, max(r[2] + r[3] for r in rows))
    with open(out, "w") as f:
        f.write("LIGGGHTS data file: bed from %s\n\n" % bed)
        f.write("%d atoms\n2 atom types\n\n" % len(rows))
        f.write("%.12e %.12e xlo xhi\n" % (-dmax, lx + dmax))
        f.write("%.12e %.12e ylo yhi\n" % (-dmax, ly + dmax))
        f.write("%.12e %.12e zlo zhi\n\n" % (-dmax, zmax + dmax))
        f.write("Atoms\n\n")
        # atom_style sphere: atom-ID atom-type diameter density x y z
        for k, (x, y, z, r) in enumerate(rows, start=1):
            f.write("%d 1 %.12e %.6e %.12e %.12e %.12e\n" % (k, 2.0 * r, rho, x, y, z))
    print(len(rows))


if __name__ == "__main__":
    main()
