#!/usr/bin/env python3
"""The split study's table from each run's summary.json (docs/validation.md).

    bench/split_study/table.py [OUT]   (default out/split-study)
"""
import csv
import json
import sys
from pathlib import Path

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/split-study")
order = ["default", "smooth_platens", "slow_rate", "moments_off", "moments_elastic",
         "moments_elastic_to_20pct", "detection_1_2", "detection_1_2_to_20pct", "parallel_bond",
         "size_spread", "parallel_bond_smooth_platens", "parallel_bond_smooth_platens_seed2"]


def end_share(run):
    """Share of the grain-pair breaks within a quarter of the column height of either platen."""
    zs = [float(r["z"]) for r in csv.DictReader(open(run / "packing.csv"))]
    lo, hi = min(zs), max(zs)
    quarter = (hi - lo) / 4
    breaks = [float(r["z"]) for r in csv.DictReader(open(run / "break_events.csv"))]
    return sum(1 for z in breaks if z < lo + quarter or z > hi - quarter) / max(len(breaks), 1)


print("| run | peak kPa | strain at peak % | bonds made | broken (tension / shear) | verdict | best plane: events, tilt | break normals ≤ 20° of horizontal | breaks in the end quarters |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for name in order:
    path = out / name / "summary.json"
    if not path.exists() or "peak_stress_pa" not in json.loads(path.read_text()):
        print(f"| `{name}` | not run or failed | | | | | | | |")
        continue
    s = json.loads(path.read_text())
    f = s["analysis"]["failure"]
    broken = s["bonds_broken_tensile"] + s["bonds_broken_shear"]
    print(f"| `{name}` | {s['peak_stress_pa'] / 1e3:.1f} | {100 * s['strain_at_peak']:.2f} | {s['bonds_initial']} "
          f"| {broken} ({s['bonds_broken_tensile']} / {s['bonds_broken_shear']}) | `{s['failure_mode']}` "
          f"| {100 * f['inlier_fraction']:.0f} %, {f['plane_tilt_deg']:.0f}° "
          f"| {100 * f['normals']['horizontal_fraction']:.0f} % | {100 * end_share(out / name):.0f} % |")
