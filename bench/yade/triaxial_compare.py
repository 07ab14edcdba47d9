#!/usr/bin/env python3
"""Side by side figures of one `dem triaxial` test and its YADE run (bench/yade/triaxial.py).

Usage (plain python3, from the repository root):
    python3 bench/yade/triaxial_compare.py OUR_TEST_DIR YADE_TAG [PLOT.png]

OUR_TEST_DIR  a test folder of `dem triaxial` (with triaxial.csv and summary.json), e.g.
              out/triaxial/confining-100kPa
YADE_TAG      bench/yade/results/<tag> without extension (reads <tag>.csv and <tag>.json)
PLOT.png      optional: q and eps_v against eps_a of both (needs matplotlib)

Both curves get the same figures, computed here the same way: the peak is the largest 5-row
moving mean of q (as CurveFigures in crates/dem-cli/src/cases/triaxial/shear.rs), eps_v at a
strain is linear between rows.
"""
import csv, json, os, sys

SMOOTHING = 5


def read_curve(path):
    with open(path) as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def mean(rows, key):
    return sum(r[key] for r in rows) / len(rows)


def figures(points, confining_pa):
    windows = [points[k:k + SMOOTHING] for k in range(len(points) - SMOOTHING + 1)]
    peak = max(windows, key=lambda w: mean(w, "q_pa"))

    def at(strain, key):
        for a, b in zip(points, points[1:]):
            if a["axial_strain"] <= strain <= b["axial_strain"]:
                w = (strain - a["axial_strain"]) / (b["axial_strain"] - a["axial_strain"])
                return a[key] + w * (b[key] - a[key])
        return points[-1][key] if abs(points[-1]["axial_strain"] - strain) < 1e-3 else float("nan")

    out = {"peak q (kPa)": mean(peak, "q_pa") / 1e3,
           "eps_a at peak (%)": 100 * mean(peak, "axial_strain"),
           "sigma3 at peak (kPa)": mean(peak, "sigma3_pa") / 1e3,
           "largest |sigma3/sigma3_0 - 1| (%)": 100 * max(abs(p["sigma3_pa"] / confining_pa - 1) for p in points)}
    for e in (0.02, 0.05, 0.10, 0.15):
        out["q at %g %% (kPa)" % (100 * e)] = at(e, "q_pa") / 1e3
    for e in (0.02, 0.05, 0.10, 0.15):
        out["eps_v at %g %% (%%)" % (100 * e)] = 100 * at(e, "volumetric_strain")
    out["largest eps_v (%)"] = 100 * max(p["volumetric_strain"] for p in points)
    out["final eps_a (%)"] = 100 * points[-1]["axial_strain"]
    out["final eps_v (%)"] = 100 * points[-1]["volumetric_strain"]
    out["rows"] = len(points)
    return out


def main():
    ours_dir, tag = sys.argv[1], sys.argv[2]
    ours = read_curve(os.path.join(ours_dir, "triaxial.csv"))
    yade = read_curve(tag + ".csv")
    with open(os.path.join(ours_dir, "summary.json")) as f:
        ours_summary = json.load(f)
    with open(tag + ".json") as f:
        yade_summary = json.load(f)
    sigma3 = ours_summary["confining_pa"]
    fo, fy = figures(ours, sigma3), figures(yade, sigma3)
    print("| figure | ours | YADE |")
    print("| --- | --- | --- |")
    for k in fo:
        print("| %s | %.4g | %.4g |" % (k, fo[k], fy[k]))
    cons = ours_summary["consolidation"]
    print("| consolidation: porosity | %.5f | %.5f |" % (cons["porosity"], yade_summary["consolidation"]["porosity"]))
    print("| consolidation: steps | %d | %d |" % (ours_summary["phases"][0]["steps"], yade_summary["steps"]["consolidation"]))
    print("| shear steps | %d | %d |" % (ours_summary["phases"][1]["steps"], yade_summary["steps"]["shear"]))
    if len(sys.argv) > 3:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
        for pts, name in ((ours, "ours"), (yade, "YADE")):
            ea = [100 * p["axial_strain"] for p in pts]
            a.plot(ea, [p["q_pa"] / 1e3 for p in pts], label=name, lw=1)
            b.plot(ea, [100 * p["volumetric_strain"] for p in pts], label=name, lw=1)
        a.set_xlabel("axial strain ε_a (%)"); a.set_ylabel("q (kPa)"); a.legend()
        b.set_xlabel("axial strain ε_a (%)"); b.set_ylabel("ε_v (%, compression +)"); b.legend()
        fig.tight_layout()
        fig.savefig(sys.argv[3], dpi=110)


if __name__ == "__main__":
    main()
