#!/usr/bin/env python3
"""A stand-in bed for testing the peer inputs without `dem bench`.

Writes N spheres of radius 1 mm in the same CSV format as `dem bench --bed-out`
(header x_m,y_m,z_m,radius_m) and prints the box as JSON on stdout.  The
spheres sit on a simple-cubic lattice whose bottom layer rests on the floor
z = 0; neighbours overlap by a hair (so they are in contact from the start)
and each centre gets a small horizontal jitter.  It is not a settled random
packing, only a bed that stays put under gravity for the few thousand steps a
timing run needs.

Usage: make_test_bed.py N OUT.csv [SEED]
"""
import json
import math
import random
import sys

R = 1e-3


def main():
    n = int(sys.argv[1])
    out = sys.argv[2]
    rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else 1)
    side = (n * 4.0 / 3.0 * math.pi * R ** 3 / 0.3) ** (1.0 / 3.0)
    pitch = 2.0 * R * (1.0 - 1e-4)               # 0.1 um overlap between neighbours
    per_row = int((side - 2.0 * R) / pitch) + 1  # lattice sites along x and y inside [R, side-R]
    rows = []
    k = 0
    while k < n:
        layer = k // (per_row * per_row)
        ix = k % per_row
        iy = (k // per_row) % per_row
        jx = rng.uniform(-1e-6, 1e-6)
        jy = rng.uniform(-1e-6, 1e-6)
        x = R + ix * pitch + jx
        y = R + iy * pitch + jy
        z = R * (1.0 - 1e-4) + layer * pitch
        rows.append((min(max(x, R), side - R), min(max(y, R), side - R), z, R))
        k += 1
    with open(out, "w") as f:
        f.write("x_m,y_m,z_m,radius_m\n")
        for r in rows:
            f.write("%.12e,%.12e,%.12e,%.12e\n" % r)
    print(json.dumps({"particles": n, "box_m": [side, side, 2.0 * side]}))


if __name__ == "__main__":
    main()
