#!/usr/bin/env python3
"""Writes slice.csv into the folder given (default: this one): a real-size
slice of the jawad cylinder, 0.1 mm grains (radii 0.049-0.05 mm)
on a square lattice of pitch 0.099 mm (most neighbours touch) filling a disk 37 mm across, LAYERS
layers high (10 layers: about 1.07e6 grains, a disk 1 mm thick)."""
import math
import os
import sys


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    layers = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    pitch, big = 0.99e-4, 0.0185
    count = int(big / pitch)
    state = 7
    k = 0
    with open(os.path.join(out, "slice.csv"), "w") as f:
        f.write("id,x,y,z,r\n")
        for layer in range(layers):
            z = 0.5 * pitch + layer * pitch
            for j in range(-count, count + 1):
                y = j * pitch
                for i in range(-count, count + 1):
                    x = i * pitch
                    if math.hypot(x, y) > big - pitch:
                        continue
                    state = (1103515245 * state + 12345) % 2**31
                    r = 0.049e-3 + 0.001e-3 * state / 2**31
                    f.write(f"{k},{x:.7f},{y:.7f},{z:.7f},{r:.9f}\n")
                    k += 1
    print(f"{k} grains in {layers} layers")


if __name__ == "__main__":
    main()
