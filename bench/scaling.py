#!/usr/bin/env python3
"""How the cost of a step grows with the number of spheres and with threads.

Runs `dem bench` (target/release/dem, built if missing) on issue 5's settled
bed at 1e3 and 1e4 spheres, and on wider beds made of copies of the 1e4 bed
(--replicate: 9e4 and 1e6 spheres, same depth, settled again as a whole),
on 1 and 2 threads, and
prints a Markdown table: time per particle-step, its ratio to the 1e4 bed,
contacts per sphere, peak resident memory per sphere, and the speed-up of 2
threads. Writes every JSON line to bench/results/scaling_<stamp>.json.

    python3 bench/scaling.py            # the whole series (about 30 minutes)
    python3 bench/scaling.py --no-1e6   # without the million-sphere bed
    python3 bench/scaling.py --only-1e6 --copies-max-steps 6000
    python3 bench/scaling.py --saved-beds --rounds 2   # time the beds saved by an earlier run

The wide beds are copies of the saved 1e4 bed, settled again as one bed on 2
threads (until the unbalanced-force ratio is below 0.01, or for at most
--copies-max-steps steps), saved, and timed from the saved file. With
--saved-beds, the beds an earlier run saved in bench/results are timed again
as they are (nothing is settled), which compares two builds on the same beds.
"""
import argparse
import datetime
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEM = os.path.join(ROOT, "target", "release", "dem")


def bench(*args):
    cmd = [DEM, "bench", "--quiet", *map(str, args)]
    print("+", " ".join(cmd[1:]), file=sys.stderr, flush=True)
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--no-1e6", action="store_true", help="skip the 1e6-sphere bed")
    parser.add_argument("--only-1e6", action="store_true", help="only the 1e6-sphere bed (needs the saved 1e4 bed)")
    parser.add_argument("--copies-max-steps", type=int, default=100000,
                        help="at most this many steps to settle the copies again (default 100000)")
    parser.add_argument("--steps", type=int, default=500, help="timed steps at 1e4 spheres (scaled with N)")
    parser.add_argument("--saved-beds", action="store_true",
                        help="time the 1e4, 9e4 and 1e6 beds saved in bench/results by an earlier run")
    parser.add_argument("--rounds", type=int, default=1,
                        help="with --saved-beds: time every bed this many times, alternating, and keep the fastest")
    opts = parser.parse_args()
    if not os.path.exists(DEM):
        subprocess.run(["cargo", "build", "--release", "-p", "dem-cli"], cwd=ROOT, check=True)
    work = os.path.join(ROOT, "bench", "results")
    os.makedirs(work, exist_ok=True)
    tile = os.path.join(work, "scaling_bed_10000.csv")

    runs = saved_bed_runs(work, opts) if opts.saved_beds else settled_bed_runs(work, tile, opts)
    report(work, runs)


def saved_bed_runs(work, opts):
    """The saved beds timed as they are, on 1 and 2 threads; the fastest of `opts.rounds` rounds."""
    beds = [(n, copies) for n, copies in ((10000, 1), (90000, 3), (1000000, 10))
            if not (opts.no_1e6 and n == 1000000) and not (opts.only_1e6 and n != 1000000)]
    best = {}
    for _ in range(opts.rounds):
        for n, copies in beds:
            bed = os.path.join(work, f"scaling_bed_{n}.csv")
            if not os.path.exists(bed):
                sys.exit(f"scaling.py: {bed} is missing: run without --saved-beds first")
            steps = max(20, opts.steps * 10000 // n)
            for threads in (1, 2):
                run = bench("--particles", n, "--replicate", copies, "--bed", bed, "--threads", threads,
                            "--steps", steps)
                key = (n, threads)
                if key not in best or run["us_per_particle_step"] < best[key]["us_per_particle_step"]:
                    best[key] = run
    return [best[key] for key in sorted(best)]


def settled_bed_runs(work, tile, opts):
    """Settles the beds (the 1e4 one, and the copies of it), saves and times them."""
    runs = []
    if not opts.only_1e6:
        runs.append(bench("--particles", 1000, "--steps", 5 * opts.steps))
        runs.append(bench("--particles", 10000, "--steps", opts.steps, "--bed-out", tile))
    for threads in (1, 2):
        runs.append(bench("--particles", 10000, "--steps", opts.steps, "--bed", tile, "--threads", threads))
    sizes = ([] if opts.only_1e6 else [(90000, 3)]) + ([] if opts.no_1e6 else [(1000000, 10)])
    for n, copies in sizes:
        steps = max(20, opts.steps * 10000 // n)
        bed = os.path.join(work, f"scaling_bed_{n}.csv")
        # The copies of the 1e4 bed settled again as one (on 2 threads), saved, then timed from the file.
        settled = bench("--particles", n, "--replicate", copies, "--copy-bed", tile, "--threads", 2, "--steps", 1,
                        "--settle-max-steps", opts.copies_max_steps, "--bed-out", bed)
        for threads in (1, 2):
            run = bench("--particles", n, "--replicate", copies, "--bed", bed, "--threads", threads, "--steps", steps)
            run["copies_settle_steps"] = settled["settle_steps"]
            run["copies_settle_unbalanced_force"] = settled["settle_unbalanced_force"]
            runs.append(run)
    return runs


def report(work, runs):
    """Saves the JSON lines and prints the Markdown table."""
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    with open(os.path.join(work, f"scaling_{stamp}.json"), "w") as f:
        json.dump({"runs": runs, "load_average": os.getloadavg()}, f, indent=1)

    base = next(r for r in runs if r["particles"] == 10000 and r["threads"] == 1)["us_per_particle_step"]
    one = {r["particles"]: r for r in runs if r["threads"] == 1}
    print("| spheres | threads | µs per particle-step | vs 1e4, 1 thread | contacts per sphere | "
          "peak memory per sphere | 2 threads speed-up |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in runs:
        n, t = r["particles"], r["threads"]
        speedup = ""
        if t == 2 and n in one:
            speedup = f"{one[n]['us_per_particle_step'] / r['us_per_particle_step']:.2f}×"
        rss = r.get("peak_rss_bytes_per_particle")
        print(f"| {n} | {t} | {r['us_per_particle_step']:.3f} | {r['us_per_particle_step'] / base:.2f} | "
              f"{r['contacts'] / n:.2f} | {rss:.0f} B | {speedup} |")
    print(f"\nload average during the run: {os.getloadavg()}")


if __name__ == "__main__":
    main()
