#!/usr/bin/env python3
"""Peer comparison of issue 5: our `dem bench`, YADE and LIGGGHTS on the same settled bed.

For each bed size N (one after the other, in one run):
  1. `dem bench --particles N --steps S --threads 1 --bed-out bed_N.csv` makes and settles
     the bed, writes it, times S steps and prints its JSON line (rate, contacts, dt, box).
  2. `dem bench --bed bed_N.csv ...` times our code again, started from the CSV like the
     peers (zero velocities, no contact history): a check of the contact counts.
  3. YADE (yade_bed.py, one thread) reads the CSV, runs WARMUP untimed steps, times S.
  4. LIGGGHTS (liggghts_bed.in, serial) reads the CSV converted to a data file, runs
     WARMUP untimed steps, times S (the "Loop time" of the second run).
Prints a table (rate, us per particle-step, contacts, ratios) and the sanity checks, and
writes results/peers_<stamp>.json and .csv (and copies to results/peers_latest.*).

Rate = particles * steps / wall seconds of the timed steps only (no setup, no warm-up).

Run as root on a fresh Debian 12: missing yade / liggghts are installed with apt-get, and
target/release/dem is built with cargo when missing (or --build to always rebuild).
See README.md in this directory.
"""
import argparse
import datetime
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
DEM = os.path.join(ROOT, "target", "release", "dem")
RADIUS = 1e-3
DENSITY = 2500.0
YOUNG = 2.16e6


def log(msg):
    print(msg, flush=True)


def nice_prefix(nice):
    return ["nice", "-n", str(nice)] if nice else []


def child_env():
    env = dict(os.environ)
    # one thread everywhere: OpenMP in YADE, any BLAS, rayon is set by --threads
    env["OMP_NUM_THREADS"] = "1"
    env["OPENBLAS_NUM_THREADS"] = "1"
    env["DEBIAN_FRONTEND"] = "noninteractive"
    # OpenMPI (LIGGGHTS is linked against it) refuses nothing for a singleton run, but
    # these keep it quiet when the script runs as root inside a container
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    env.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
    return env


def run(cmd, cwd=None, stdout_path=None, check=True):
    """Run cmd, return its stdout (also saved to stdout_path); raise with the tail on failure."""
    p = subprocess.run(cmd, cwd=cwd, env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True)
    if stdout_path:
        with open(stdout_path, "w") as f:
            f.write(p.stdout)
            if p.stderr:
                f.write("\n--- stderr ---\n" + p.stderr)
    if check and p.returncode != 0:
        tail = "\n".join((p.stdout + "\n" + p.stderr).strip().splitlines()[-25:])
        raise RuntimeError("command failed (exit %d): %s\n%s" % (p.returncode, " ".join(cmd), tail))
    return p.stdout


# ---------------------------------------------------------------- tools
def apt_install(packages):
    if os.geteuid() != 0:
        raise RuntimeError("%s missing and not root: install them with apt-get install -y %s"
                           % (", ".join(packages), " ".join(packages)))
    log("installing %s with apt-get ..." % " ".join(packages))
    env = child_env()
    subprocess.run(["apt-get", "update"], env=env, check=True, stdout=subprocess.DEVNULL)
    subprocess.run(["apt-get", "install", "-y"] + packages, env=env, check=True,
                   stdout=subprocess.DEVNULL)


def ensure_peers(codes, no_install):
    want = []
    if "yade" in codes and not shutil.which("yade"):
        want.append("yade")
    if "liggghts" in codes and not shutil.which("liggghts"):
        want.append("liggghts")
    if want:
        if no_install:
            raise RuntimeError("missing: %s (and --no-install given)" % " ".join(want))
        apt_install(want)
    for c in ("yade", "liggghts"):
        if c in codes and not shutil.which(c):
            raise RuntimeError("%s still not found after apt-get" % c)


def ensure_dem(build, nice, ranks=1):
    # Several ranks need the MPI build (feature `mpi`), which runs on one rank as well.
    features = ["--features", "mpi"] if ranks > 1 else []
    if build or ranks > 1 or not os.path.exists(DEM):
        log("building %s (cargo build --release -p dem-cli %s) ..." % (DEM, " ".join(features)))
        subprocess.run(nice_prefix(nice) + ["cargo", "build", "--release", "-p", "dem-cli"] + features, cwd=ROOT,
                       check=True)
    help_text = run([DEM, "bench", "--help"], check=False)
    if "--bed-out" not in help_text:
        raise RuntimeError("%s has no `bench --bed-out` (dem bench not in this tree yet?)" % DEM)


def versions(codes, cwd):
    v = {}
    if "yade" in codes:
        out = run(["yade", "--version"], check=False)
        m = re.search(r"Yade version:\s*(\S+)", out)
        v["yade"] = m.group(1) if m else out.strip()[-40:]
    if "liggghts" in codes:
        # cwd: LIGGGHTS writes log.liggghts even for -h
        p = subprocess.run(["liggghts", "-h"], env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           universal_newlines=True, input="", cwd=cwd)
        m = re.search(r"Version (LIGGGHTS-PUBLIC [^,]+)", p.stdout)
        v["liggghts"] = m.group(1) if m else "?"
    if os.path.exists(DEM):
        v["dem_git"] = run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], check=False).strip()
    return v


# ---------------------------------------------------------------- the three codes
def last_json_line(text):
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{") and line.endswith("}"):
            return json.loads(line)
    raise RuntimeError("no JSON line in output:\n" + text[-2000:])


def mpirun_prefix(ranks):
    """`mpirun -n P` for P > 1 ranks (as root, with --allow-run-as-root); nothing for one."""
    if ranks <= 1:
        return []
    root = ["--allow-run-as-root"] if os.geteuid() == 0 else []
    return ["mpirun"] + root + ["-n", str(ranks)]


def run_dem(n, steps, work, nice, bed_in=None, bed_out=None, tag="dem", ranks=1):
    cmd = nice_prefix(nice) + mpirun_prefix(ranks) + [DEM, "bench", "--particles", str(n), "--steps", str(steps),
                                                      "--threads", "1", "--quiet"]
    if bed_out:
        cmd += ["--bed-out", bed_out]
    if bed_in:
        cmd += ["--bed", bed_in]
    out = run(cmd, stdout_path=os.path.join(work, "%s_%d.txt" % (tag, n)))
    r = last_json_line(out)
    r["contacts_sphere_sphere"] = r.get("contacts")
    r["contacts_sphere_wall"] = r.get("wall_contacts")
    return r


def run_yade(n, steps, warmup, bed, box, dt, work, nice, verlet):
    out_json = os.path.join(work, "yade_%d.json" % n)
    cmd = nice_prefix(nice) + ["yade", "-n", "-j1", "-x", os.path.join(HERE, "yade_bed.py"), bed,
                               repr(box[0]), repr(box[1]), repr(box[2]), repr(dt), str(warmup), str(steps), out_json]
    if verlet is not None:
        cmd.append(repr(verlet))
    run(cmd, cwd=work, stdout_path=os.path.join(work, "yade_%d.txt" % n))
    with open(out_json) as f:
        r = json.load(f)
    r["contacts_sphere_sphere"] = r["after_timed"]["contacts_sphere_sphere"]
    r["contacts_sphere_wall"] = r["after_timed"]["contacts_sphere_wall"]
    return r


def parse_peers_line(text, key):
    m = re.search(r"^PEERS %s (.*)$" % key, text, re.M)
    if not m:
        raise RuntimeError("LIGGGHTS log has no 'PEERS %s' line" % key)
    toks = m.group(1).split()
    if key == "settled":
        toks = toks[2:]
    d = {toks[i]: float(toks[i + 1]) for i in range(0, len(toks) - 1, 2)}
    return {"contacts_sphere_sphere": int(round(d["ss"])), "contacts_sphere_wall": int(round(d["sw"])),
            "contacts": int(round(d["ss"] + d["sw"])), "kinetic_energy_J": d["ke_J"] + d["erot_J"],
            "translational_ke_J": d["ke_J"], "rotational_ke_J": d["erot_J"], "max_speed_m_s": d["vmax"]}


def run_liggghts(n, steps, warmup, bed, box, dt, work, nice, skin, rollfric, ke_rest, settle_max, ranks=1):
    data = os.path.join(work, "bed_%d.data" % n)
    run([sys.executable, os.path.join(HERE, "csv_to_liggghts.py"), bed, repr(box[0]), repr(box[1]), repr(box[2]),
         repr(DENSITY), data])
    logf = os.path.join(work, "liggghts_%d_%d.log" % (n, ranks))
    cmd = nice_prefix(nice) + mpirun_prefix(ranks) + ["liggghts", "-in", os.path.join(HERE, "liggghts_bed.in"), "-echo", "none",
                               "-screen", "none", "-nocite", "-log", logf,
                               "-var", "data", data, "-var", "lx", repr(box[0]), "-var", "ly", repr(box[1]),
                               "-var", "dt", repr(dt), "-var", "warmup", str(warmup), "-var", "steps", str(steps),
                               "-var", "radius", repr(RADIUS), "-var", "skin", repr(skin),
                               "-var", "rollfric", repr(rollfric), "-var", "kerest", repr(ke_rest * n),
                               "-var", "settlemax", str(settle_max), "-var", "px", str(ranks)]
    run(cmd, cwd=work, stdout_path=os.path.join(work, "liggghts_%d_%d.txt" % (n, ranks)))
    with open(logf) as f:
        text = f.read()
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
    timed = [lp for lp in loops if int(lp[2]) == steps]
    if not timed:
        raise RuntimeError("no 'Loop time ... for %d steps' in %s" % (steps, logf))
    # with warmup == steps the first match is the warm-up: the timed run is the last one of S steps
    wall = float(timed[-1][0])
    atoms = int(timed[-1][3])
    if atoms != n:
        raise RuntimeError("LIGGGHTS lost atoms: %d of %d left" % (atoms, n))
    settled = parse_peers_line(text, "settled")
    settled["steps"] = int(re.search(r"^PEERS settled steps (\d+)", text, re.M).group(1))
    settled["at_rest"] = settled["kinetic_energy_J"] < ke_rest * n
    after_warmup = parse_peers_line(text, "after_warmup")
    after_timed = parse_peers_line(text, "after_timed")
    builds = re.findall(r"Neighbor list builds = (\d+)", text)
    return {"code": "liggghts", "particles": n, "steps": steps, "warmup_steps": warmup, "threads": 1, "ranks": ranks,
            "dt_s": dt, "box_m": box, "skin_m": skin, "wall_s": wall,
            "particle_steps_per_s": n * steps / wall, "us_per_particle_step": 1e6 * wall / (n * steps),
            "contacts": after_timed["contacts_sphere_sphere"],
            "contacts_sphere_sphere": after_timed["contacts_sphere_sphere"],
            "contacts_sphere_wall": after_timed["contacts_sphere_wall"],
            "rolling_friction": rollfric, "settle": settled,
            "neighbor_builds_timed": int(builds[-2]) if len(builds) > 1 else None,
            "after_warmup": after_warmup, "after_timed": after_timed}


# ---------------------------------------------------------------- repeat, pick, check, print
def best(runs):
    """The fastest of repeated runs (the least disturbed by other load); keeps all rates."""
    b = max(runs, key=lambda r: r["particle_steps_per_s"])
    b = dict(b)
    b["repeats"] = len(runs)
    b["all_particle_steps_per_s"] = [r["particle_steps_per_s"] for r in runs]
    if len(runs) > 1:
        b["median_particle_steps_per_s"] = statistics.median(b["all_particle_steps_per_s"])
    return b


def bed_stats(path):
    zs, n = [], 0
    with open(path) as f:
        f.readline()
        for line in f:
            if line.strip():
                zs.append(float(line.split(",")[2]))
                n += 1
    return {"spheres": n, "top_z_m": max(zs) + RADIUS, "mean_z_m": sum(zs) / n}


def sanity(n, rows):
    """Contacts of every code beside ours (from the settled run), and the bed's motion."""
    lines, flags = [], []
    ref = rows.get("dem")
    ref_ss = ref["contacts_sphere_sphere"] if ref else None
    for key in ("dem", "dem_from_csv", "dem_ranks", "yade", "liggghts", "liggghts_ranks"):
        r = rows.get(key)
        if not r:
            continue
        aw = r.get("after_warmup", {})
        ss, sw = r.get("contacts_sphere_sphere"), r.get("contacts_sphere_wall")
        rel = (ss / ref_ss - 1.0) if (ref_ss and ss is not None) else None
        motion = ""
        if "after_timed" in r:
            motion = "KE %.3g J, vmax %.3g m/s after the timed steps" % (
                r["after_timed"]["kinetic_energy_J"], r["after_timed"]["max_speed_m_s"])
        warm = ""
        if aw:
            warm = " | after warm-up: %d + %d, KE %.3g J, vmax %.3g m/s" % (
                aw["contacts_sphere_sphere"], aw["contacts_sphere_wall"], aw["kinetic_energy_J"],
                aw["max_speed_m_s"])
        lines.append("  %-13s contacts sphere-sphere %6s, sphere-wall %5s%s  %s%s" % (
            key, ss, sw, "" if rel is None else " (%+.1f%% vs dem)" % (100 * rel), motion, warm))
        st = r.get("settle")
        if st:
            lines.append("  %-13s re-settled %d steps before the warm-up (%s): KE %.3g J, %d + %d contacts" % (
                "", st["steps"], "at rest" if st["at_rest"] else "NOT at rest: step cap hit",
                st["kinetic_energy_J"], st["contacts_sphere_sphere"], st["contacts_sphere_wall"]))
            if not st["at_rest"]:
                flags.append("%s: bed not at rest after %d re-settling steps" % (key, st["steps"]))
        if rel is not None and abs(rel) > 0.10:
            flags.append("%s: sphere-sphere contacts differ from ours by %+.0f%%" % (key, 100 * rel))
        # at rest: mean kinetic energy per sphere below 1e-10 J (an rms speed of ~4 mm/s for
        # these 1 mm spheres); the max speed is only printed, a single rattler dominates it
        if "after_timed" in r and r["after_timed"]["kinetic_energy_J"] > 1e-10 * n:
            flags.append("%s: bed not at rest (kinetic energy %.3g J, %.3g J per sphere)"
                         % (key, r["after_timed"]["kinetic_energy_J"], r["after_timed"]["kinetic_energy_J"] / n))
    return lines, flags


def fmt_rate(x):
    return "%.3g" % x if x else "-"


def table(results):
    hdr = ("code", "particles", "threads x ranks", "particle_steps_per_s", "us_per_particle_step", "contacts",
           "wall_contacts", "ours/this")
    rows = []
    for res in results:
        ours = res["codes"].get("dem", {}).get("particle_steps_per_s")
        for key in ("dem", "dem_from_csv", "dem_ranks", "yade", "liggghts", "liggghts_ranks"):
            r = res["codes"].get(key)
            if not r:
                continue
            rate = r["particle_steps_per_s"]
            ranks = r.get("ranks", 1)
            ranks = ranks["ranks"] if isinstance(ranks, dict) else ranks
            rows.append((key, str(res["particles"]), "1 x %s" % ranks, fmt_rate(rate), "%.4f" % (1e6 / rate),
                         str(r.get("contacts_sphere_sphere")), str(r.get("contacts_sphere_wall")),
                         "%.2f" % (ours / rate) if ours else "-"))
    w = [max(len(h), *(len(r[k]) for r in rows)) if rows else len(h) for k, h in enumerate(hdr)]
    out = ["  ".join(h.ljust(w[k]) for k, h in enumerate(hdr)), "  ".join("-" * x for x in w)]
    out += ["  ".join(c.rjust(w[k]) if k else c.ljust(w[k]) for k, c in enumerate(r)) for r in rows]
    return "\n".join(out)


def write_csv(path, results):
    with open(path, "w") as f:
        f.write("code,particles,threads,steps,particle_steps_per_s,us_per_particle_step,contacts_sphere_sphere,"
                "contacts_sphere_wall,dt_s,ours_over_this,repeats\n")
        for res in results:
            ours = res["codes"].get("dem", {}).get("particle_steps_per_s")
            for key, r in res["codes"].items():
                rate = r["particle_steps_per_s"]
                f.write("%s,%d,1,%d,%.6g,%.6g,%s,%s,%.6g,%s,%d\n" % (
                    key, res["particles"], res["steps"], rate, 1e6 / rate, r.get("contacts_sphere_sphere"),
                    r.get("contacts_sphere_wall"), r.get("dt_s", float("nan")),
                    "%.4g" % (ours / rate) if ours else "", r.get("repeats", 1)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, nargs="+", default=[2000, 10000])
    ap.add_argument("--steps", type=int, default=1000, help="timed steps (default 1000)")
    ap.add_argument("--warmup", type=int, default=100, help="untimed peer steps before the timed ones (100)")
    ap.add_argument("--repeat", type=int, default=1, help="time each code this many times, keep the fastest")
    ap.add_argument("--in-turn", action="store_true",
                    help="time `dem bench --bed` and LIGGGHTS alternately, --repeat pairs, and give each pair's "
                         "ratio (needs dem and liggghts in --codes)")
    ap.add_argument("--codes", default="dem,yade,liggghts",
                    help="comma list of dem,yade,liggghts (default all three)")
    ap.add_argument("--no-dem-from-csv", action="store_true",
                    help="skip the second `dem bench --bed` run from the CSV (a check of contact counts)")
    ap.add_argument("--bed", help="use this bed CSV instead of dem's (needs --box and --dt; for tests)")
    ap.add_argument("--box", type=float, nargs=3, metavar=("LX", "LY", "LZ"))
    ap.add_argument("--dt", type=float, help="time step (default: dem's dt_s)")
    ap.add_argument("--skin", type=float, default=0.1 * RADIUS, help="LIGGGHTS neighbour skin, m (0.1 R)")
    ap.add_argument("--yade-verlet", type=float, default=0.1 * RADIUS,
                    help="YADE collider verletDist, m (0.1 R, the same skin as ours and LIGGGHTS'; "
                         "-0.5 = YADE's default 0.5 R)")
    ap.add_argument("--liggghts-rolling", type=float, default=0.1,
                    help="LIGGGHTS coefficientRollingFriction (0.1: epsd2's torque cap 0.1*R/2*Fn equals ours "
                         "0.05*R*Fn)")
    ap.add_argument("--rest-ke", type=float, default=1e-11,
                    help="LIGGGHTS re-settles the loaded bed until its kinetic energy per sphere is below this, J")
    ap.add_argument("--settle-max", type=int, default=60000, help="at most this many LIGGGHTS re-settling steps")
    ap.add_argument("--nice", type=int, default=0, help="run every code under nice -n NICE (0 = not)")
    ap.add_argument("--build", action="store_true", help="rebuild target/release/dem first")
    ap.add_argument("--ranks", type=int, default=1,
                    help="also time dem and LIGGGHTS under mpirun -n RANKS, one thread each (rows dem_ranks, "
                         "liggghts_ranks); builds dem with --features mpi")
    ap.add_argument("--no-install", action="store_true", help="do not apt-get missing yade/liggghts")
    ap.add_argument("--out-dir", default=os.path.join(HERE, "results"))
    a = ap.parse_args()
    codes = [c.strip() for c in a.codes.split(",") if c.strip()]
    for c in codes:
        if c not in ("dem", "yade", "liggghts"):
            ap.error("unknown code %r" % c)
    if a.in_turn and not {"dem", "liggghts"} <= set(codes):
        ap.error("--in-turn needs dem and liggghts in --codes")
    if a.bed and not (a.box and a.dt):
        ap.error("--bed needs --box LX LY LZ and --dt")
    if a.bed and len(a.particles) != 1:
        ap.error("--bed goes with a single --particles")

    ensure_peers(codes, a.no_install)
    if "dem" in codes or not a.bed:
        ensure_dem(a.build, a.nice, a.ranks)
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    work_root = os.path.join(a.out_dir, "work_" + stamp)
    os.makedirs(work_root, exist_ok=True)
    meta = {"stamp": stamp, "ranks": a.ranks, "host": os.uname().nodename, "cpus": os.cpu_count(),
            "loadavg_start": list(os.getloadavg()), "versions": versions(codes, work_root),
            "steps": a.steps, "warmup": a.warmup, "repeat": a.repeat, "in_turn": a.in_turn, "skin_m": a.skin,
            "yade_verlet_m": a.yade_verlet, "nice": a.nice, "liggghts_rolling_friction": a.liggghts_rolling,
            "liggghts_rest_ke_per_sphere_J": a.rest_ke, "liggghts_settle_max": a.settle_max}
    log("peer comparison: particles %s, %d timed steps, %d warm-up steps, repeat %d; load %.2f"
        % (a.particles, a.steps, a.warmup, a.repeat, meta["loadavg_start"][0]))
    log("versions: %s" % meta["versions"])

    results = []
    all_flags = []
    for n in a.particles:
        work = os.path.join(work_root, str(n))
        os.makedirs(work, exist_ok=True)
        rows = {}
        t0 = time.time()
        if a.bed:
            bed, box, dt = os.path.abspath(a.bed), list(a.box), a.dt
        else:
            bed = os.path.join(work, "bed_%d.csv" % n)
            log("[%d] dem bench (settle, write the bed, time %d steps) ..." % (n, a.steps))
            first = run_dem(n, a.steps, work, a.nice, bed_out=bed)
            runs = [first] + [run_dem(n, a.steps, work, a.nice, bed_out=None, bed_in=None)
                              for _ in range(0 if a.in_turn else a.repeat - 1)] if "dem" in codes else [first]
            if "dem" in codes:
                rows["dem"] = best(runs)
            box, dt = first["box_m"], (a.dt or first["dt_s"])
        if a.in_turn:
            log("[%d] dem bench --bed and LIGGGHTS in turn, %d pairs ..." % (n, a.repeat))
            ours_runs, theirs_runs = [], []
            for _ in range(a.repeat):
                ours_runs.append(run_dem(n, a.steps, work, a.nice, bed_in=bed, tag="dem_from_csv"))
                theirs_runs.append(run_liggghts(n, a.steps, a.warmup, bed, box, dt, work, a.nice, a.skin,
                                                a.liggghts_rolling, a.rest_ke, a.settle_max))
            rows["dem_from_csv"], rows["liggghts"] = best(ours_runs), best(theirs_runs)
            pair_ratios = [o["particle_steps_per_s"] / t["particle_steps_per_s"]
                           for o, t in zip(ours_runs, theirs_runs)]
            in_turn = {"pair_ratios_ours_over_liggghts": pair_ratios,
                       "median_pair_ratio": statistics.median(pair_ratios),
                       "pairs_at_or_above_1": sum(r >= 1.0 for r in pair_ratios)}
        elif "dem" in codes and not a.no_dem_from_csv:
            log("[%d] dem bench --bed (from the CSV, like the peers) ..." % n)
            rows["dem_from_csv"] = best([run_dem(n, a.steps, work, a.nice, bed_in=bed, tag="dem_from_csv")
                                         for _ in range(a.repeat)])
        if "yade" in codes:
            log("[%d] YADE ..." % n)
            rows["yade"] = best([run_yade(n, a.steps, a.warmup, bed, box, dt, work, a.nice, a.yade_verlet)
                                 for _ in range(a.repeat)])
        if "liggghts" in codes and not a.in_turn:
            log("[%d] LIGGGHTS ..." % n)
            rows["liggghts"] = best([run_liggghts(n, a.steps, a.warmup, bed, box, dt, work, a.nice, a.skin,
                                                  a.liggghts_rolling, a.rest_ke, a.settle_max)
                                     for _ in range(a.repeat)])
        if a.ranks > 1 and "dem" in codes:
            log("[%d] dem bench --bed on %d ranks ..." % (n, a.ranks))
            rows["dem_ranks"] = best([run_dem(n, a.steps, work, a.nice, bed_in=bed, tag="dem_ranks", ranks=a.ranks)
                                      for _ in range(a.repeat)])
        if a.ranks > 1 and "liggghts" in codes:
            log("[%d] LIGGGHTS on %d ranks ..." % (n, a.ranks))
            rows["liggghts_ranks"] = best([run_liggghts(n, a.steps, a.warmup, bed, box, dt, work, a.nice, a.skin,
                                                        a.liggghts_rolling, a.rest_ke, a.settle_max, a.ranks)
                                           for _ in range(a.repeat)])
        # The bed's path relative to the repository, so results hold no machine's paths.
        res = {"particles": n, "steps": a.steps, "warmup": a.warmup, "bed_csv": os.path.relpath(bed, ROOT),
               "box_m": box, "dt_s": dt,
               "bed": bed_stats(bed), "codes": rows, "elapsed_s": time.time() - t0}
        ours = rows.get("dem", {}).get("particle_steps_per_s")
        if ours:
            res["ratios"] = {"ours_over_%s" % k: ours / rows[k]["particle_steps_per_s"]
                             for k in ("liggghts", "yade") if k in rows}
        if "dem_ranks" in rows and "liggghts_ranks" in rows:
            res.setdefault("ratios", {})["ours_ranks_over_liggghts_ranks"] = (
                rows["dem_ranks"]["particle_steps_per_s"] / rows["liggghts_ranks"]["particle_steps_per_s"])
        if a.in_turn:
            res["in_turn"] = in_turn
        lines, flags = sanity(n, rows)
        res["sanity"] = {"lines": lines, "flags": flags}
        all_flags += ["[%d] %s" % (n, f) for f in flags]
        log("[%d] done in %.0f s; bed: %d spheres, top at %.2f mm, dt %.4g s, box %s mm"
            % (n, res["elapsed_s"], res["bed"]["spheres"], 1e3 * res["bed"]["top_z_m"], dt,
               "x".join("%.2f" % (1e3 * b) for b in box)))
        for line in lines:
            log(line)
        results.append(res)

    meta["loadavg_end"] = list(os.getloadavg())
    os.makedirs(a.out_dir, exist_ok=True)
    base = os.path.join(a.out_dir, "peers_" + stamp)
    with open(base + ".json", "w") as f:
        json.dump({"meta": meta, "results": results}, f, indent=1)
    write_csv(base + ".csv", results)
    for ext in (".json", ".csv"):
        shutil.copyfile(base + ext, os.path.join(a.out_dir, "peers_latest" + ext))

    log("")
    log(table(results))
    log("")
    for res in results:
        for k, v in sorted(res.get("ratios", {}).items()):
            log("%6d spheres: %s = %.2f" % (res["particles"], k.replace("_over_", " / "), v))
    for res in results:
        t = res.get("in_turn")
        if t:
            log("%6d spheres, in turn: dem_from_csv / liggghts pair by pair %s; median %.3f, %d of %d at or above 1"
                % (res["particles"], " ".join("%.3f" % r for r in t["pair_ratios_ours_over_liggghts"]),
                   t["median_pair_ratio"], t["pairs_at_or_above_1"], len(t["pair_ratios_ours_over_liggghts"])))
    log("load average %.2f at the start, %.2f at the end (%d cpus)"
        % (meta["loadavg_start"][0], meta["loadavg_end"][0], meta["cpus"]))
    if all_flags:
        log("sanity warnings:")
        for fl in all_flags:
            log("  " + fl)
    else:
        log("sanity: contact counts within 10% of ours, beds at rest")
    log("written %s.json and .csv (work files in %s)" % (base, work_root))


if __name__ == "__main__":
    try:
        main()
    except RuntimeError as e:
        print("error: %s" % e, file=sys.stderr)
        sys.exit(1)
