#!/usr/bin/env python3
"""The cluster projection of docs/performance.md ("Several processes"): the
time per step of the unscaled jawad specimen (a cylinder 37 mm across and
80 mm tall of 0.1 mm grains at porosity 0.3767, about 1e8 of them) on P
ranks, from numbers measured on this machine and a stated network.

Model, per rank and step (slabs along the cylinder's axis, as the engine
cuts them; cubes of recursive bisection for comparison):
  compute  = (owned + g * ghosts) * c          c: measured s per particle-step
                                               on one core; g: the cost of a
                                               ghost relative to an owned sphere
                                               (its crossing pairs computed
                                               again, its integration)
  messages = ghosts * 73 B / bandwidth + k * latency(P)
                                               73 B: one sphere's motion
                                               (position, velocity, spin, alive);
                                               k collectives per step
  latency(P) = alpha * P for the engine's one all-to-all per step (every
               rank posts a message to every rank, most of them empty),
               alpha * log2(P) for each of the other k - 1 (all-gathers)
Ghosts: every sphere within the ghost layer (2.5 r_max + skin) of a rank's
slab on another rank: two faces of the cylinder's cross-section per slab,
while a slab is thicker than the layer; cubes: six faces of (V/P)^(2/3).
"""
import argparse
import math


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cost-us", type=float, default=0.25,
                    help="measured µs per particle-step on one core (dem bench, 1e5 bed)")
    ap.add_argument("--ghost-cost", type=float, default=1.0,
                    help="cost of a ghost relative to an owned sphere (an estimate: see docs)")
    ap.add_argument("--latency-us", type=float, default=1.5, help="network latency per message, µs")
    ap.add_argument("--bandwidth-gbs", type=float, default=10.0, help="network bandwidth per rank, GB/s")
    ap.add_argument("--collectives", type=int, default=5, help="collectives per step (counted: 5)")
    ap.add_argument("--ranks", type=int, nargs="+", default=[64, 256, 1024])
    a = ap.parse_args()

    radius = 0.05e-3          # m: grains of 0.1 mm diameter
    porosity = 0.3767
    diameter, height = 37e-3, 80e-3
    area = math.pi * diameter ** 2 / 4
    volume = area * height
    grain = 4 / 3 * math.pi * radius ** 3
    n = volume * (1 - porosity) / grain
    density = n / volume      # grains per m³
    skin = 0.1 * radius
    layer = 2.5 * radius + skin
    c = a.cost_us * 1e-6
    print(f"unscaled jawad: {n:.3g} grains of r = {radius*1e3:.3f} mm; ghost layer {layer*1e3:.3f} mm; "
          f"slabs thicker than the layer up to {int(height / layer)} ranks")
    print(f"network: latency {a.latency_us} µs, {a.bandwidth_gbs} GB/s; {a.collectives} collectives per step; "
          f"{a.cost_us} µs per particle-step per core, ghost cost {a.ghost_cost}")
    print()
    print("| ranks | cut | owned | ghosts | compute ms | ghost bytes MB | messages ms | step ms | comm share |")
    print("| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for p in a.ranks:
        owned = n / p
        for cut in ("slabs", "cubes"):
            if cut == "slabs":
                if height / p < layer:
                    print(f"| {p} | slabs | {owned:.3g} | – | – | – | – | – | slabs thinner than the ghost layer |")
                    continue
                ghosts = 2 * area * layer * density
                # one all-to-all (every rank to every rank), the rest all-gathers
                latency = a.latency_us * 1e-6 * (p + (a.collectives - 1) * math.log2(p))
            else:
                side = (volume / p) ** (1 / 3)
                ghosts = 6 * side ** 2 * layer * density
                # messages to the 26 neighbours only (what the engine would need)
                latency = a.latency_us * 1e-6 * (26 + (a.collectives - 1) * math.log2(p))
            compute = (owned + a.ghost_cost * ghosts) * c
            bytes_ = ghosts * 73
            messages = bytes_ / (a.bandwidth_gbs * 1e9) + latency
            step = compute + messages
            print(f"| {p} | {cut} | {owned:.3g} | {ghosts:.3g} | {compute*1e3:.1f} | {bytes_/1e6:.1f} | "
                  f"{messages*1e3:.2f} | {step*1e3:.1f} | {messages/step:.0%} |")
    print()
    print("cubes: recursive bisection with messages to the 26 neighbours only; the engine now cuts slabs and "
          "uses all-to-all collectives (latency x P).")


if __name__ == "__main__":
    main()
