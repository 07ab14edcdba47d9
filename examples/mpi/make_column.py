#!/usr/bin/env python3
"""Writes column.csv beside this file: 8 x 8 x 24 spheres of radius 0.9-1.0 mm
on a 2.0 mm lattice (a column 16 x 16 x 48 mm standing on z = 0), with
reproducible pseudo-random radii (no dependency beyond Python)."""
import os

def main():
    here = os.path.dirname(os.path.abspath(__file__))
    state = 12345
    rows = ["id,x,y,z,r"]
    k = 0
    for layer in range(24):
        for j in range(8):
            for i in range(8):
                state = (1103515245 * state + 12345) % 2**31
                r = 0.0009 + 0.0001 * state / 2**31
                x, y, z = 0.001 + 0.002 * i, 0.001 + 0.002 * j, 0.001 + 0.002 * layer
                rows.append(f"{k},{x:.6f},{y:.6f},{z:.6f},{r:.7f}")
                k += 1
    with open(os.path.join(here, "column.csv"), "w") as f:
        f.write("\n".join(rows) + "\n")

if __name__ == "__main__":
    main()
