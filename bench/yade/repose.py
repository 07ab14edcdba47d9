# -*- coding: utf-8 -*-
"""Case 1 `repose` (cases.md) run in YADE 2023.02a, as a reference for the Rust code.

Usage (batch, one thread):
    yade -n -j1 -x bench/yade/repose.py SEED [OUTDIR]

SEED   integer seed of the random cloud (default 1)
OUTDIR output directory (default: results/ next to this script)

Writes OUTDIR/repose_seed<SEED>_final.csv    (x,y,z,r in m, final pile)
       OUTDIR/repose_seed<SEED>_settled.csv  (x,y,z,r in m, before wall removal)
       OUTDIR/repose_seed<SEED>.json         (angles, H, steps, times, caps, profile)
       OUTDIR/repose_seed<SEED>_log.csv      (time, step, unbalanced force, n beads)
"""
import sys, os, math, json, time

from yade import pack, utils

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
from flow_common import (MU, PHI_WALL, DAMPING, DT_FACTOR, UNB_TOL, CHECK_EVERY, cohfrict,  # noqa: E402
                         engines)

# ---------------------------------------------------------------- arguments
args = [a for a in sys.argv[1:]]
SEED = int(args[0]) if len(args) > 0 else int(os.environ.get("SEED", "1"))
here = os.path.dirname(os.path.abspath(sys.argv[0]))
OUTDIR = args[1] if len(args) > 1 else os.path.join(here, "results")
os.makedirs(OUTDIR, exist_ok=True)
tag = "repose_seed%d" % SEED

# ---------------------------------------------------------------- inputs (cases.md, case 1)
mm = 1e-3
LX, LY, LZ = 80 * mm, 8 * mm, 40 * mm        # pan interior (LZ: nominal height)
FILL_Z = 80 * mm                              # taller fill region (allowed by cases.md)
WALL_TOP = 90 * mm                            # walls must confine the taller cloud
X_MIN, X_MAX = -120 * mm, 200 * mm            # extent of floor and long walls
N = 2000
D = 2 * mm
R = D / 2
T = 1 * mm                                    # half-thickness of the wall boxes

SETTLE_CAP = 3.0                              # s simulated, fill settling
RUN_CAP = 6.0                                 # s simulated, after wall removal
Z_DELETE = -5 * mm                            # beads below this have left the floor
# Optional guard (default 0 = off, i.e. exactly cases.md): in the fill phase, do not accept the
# unbalanced-force test before this much simulated time. Set env MIN_SETTLE_T (s) to use it.
MIN_SETTLE_T = float(os.environ.get("MIN_SETTLE_T", "0"))
# Optional diagnostic (default 0 = off): after the stop, run EXTRA_T more seconds (env EXTRA_T)
# and measure again, to see how much the result depends on the stop criterion.
EXTRA_T = float(os.environ.get("EXTRA_T", "0"))

# ---------------------------------------------------------------- materials
beadMat = cohfrict(math.atan(MU), "bead")
wallMat = cohfrict(PHI_WALL, "wall")

# ---------------------------------------------------------------- walls (thin fixed boxes)
xc, xh = 0.5 * (X_MIN + X_MAX), 0.5 * (X_MAX - X_MIN)
zc, zh = 0.5 * WALL_TOP, 0.5 * WALL_TOP
floor_id = O.bodies.append(utils.box(center=(xc, 0.5 * LY, -T), extents=(xh, 0.5 * LY + 2 * T, T),
                                     fixed=True, material=wallMat))
ywall0 = O.bodies.append(utils.box(center=(xc, -T, zc), extents=(xh, T, zh), fixed=True, material=wallMat))
ywall1 = O.bodies.append(utils.box(center=(xc, LY + T, zc), extents=(xh, T, zh), fixed=True, material=wallMat))
xwall0 = O.bodies.append(utils.box(center=(-T, 0.5 * LY, zc), extents=(T, 0.5 * LY, zh), fixed=True, material=wallMat))
xwall1 = O.bodies.append(utils.box(center=(LX + T, 0.5 * LY, zc), extents=(T, 0.5 * LY, zh), fixed=True, material=wallMat))

# ---------------------------------------------------------------- beads: random non-overlapping cloud
sp = pack.SpherePack()
nmade = sp.makeCloud(minCorner=(0, 0, 0), maxCorner=(LX, LY, FILL_Z), rMean=R, rRelFuzz=0.0,
                     num=N, periodic=False, seed=SEED)
if nmade != N:
    raise RuntimeError("makeCloud placed %d of %d spheres" % (nmade, N))
bead_ids = [O.bodies.append(utils.sphere(c, r, material=beadMat)) for c, r in sp]

# ---------------------------------------------------------------- engines
O.engines = engines()
O.dt = DT_FACTOR * utils.PWaveTimeStep()

# ---------------------------------------------------------------- helpers
log_rows = []


def remove_lost():
    lost = [b.id for b in O.bodies if isinstance(b.shape, Sphere) and b.state.pos[2] < Z_DELETE]
    for i in lost:
        O.bodies.erase(i)
    return len(lost)


def n_beads():
    return sum(1 for b in O.bodies if isinstance(b.shape, Sphere))


def bead_motion():
    """max bead speed (m/s) and total kinetic energy (J, translational + rotational)."""
    vmax, ek = 0.0, 0.0
    for b in O.bodies:
        if isinstance(b.shape, Sphere):
            v = b.state.vel.norm()
            vmax = max(vmax, v)
            ek += 0.5 * b.state.mass * v * v + 0.5 * b.state.inertia[0] * b.state.angVel.squaredNorm()
    return vmax, ek


def moving_beads(vtol=0.01):
    """beads faster than vtol (m/s): count, and the (x, z, speed) of the fastest ten."""
    mv = sorted(((b.state.vel.norm(), b.state.pos[0], b.state.pos[2]) for b in O.bodies
                 if isinstance(b.shape, Sphere) and b.state.vel.norm() > vtol), reverse=True)
    return {"v_tol": vtol, "count": len(mv), "fastest_x_z_v": [[x, z, v] for v, x, z in mv[:10]]}


def run_until_stable(t_cap, phase, t_min=0.0):
    """Run in chunks of CHECK_EVERY steps until unbalancedForce() < UNB_TOL or the simulated time
    spent in this phase exceeds t_cap. Returns (capped, unb, t_phase, steps_phase, n_deleted)."""
    t0, it0 = O.time, O.iter
    deleted = 0
    while True:
        O.run(CHECK_EVERY, True)
        deleted += remove_lost()
        unb = utils.unbalancedForce()
        t_ph = O.time - t0
        vmax, ek = bead_motion()
        log_rows.append((phase, O.time, O.iter, unb, vmax, ek, n_beads()))
        if unb == unb and unb < UNB_TOL and t_ph >= t_min:   # unb == unb: reject NaN (no contacts yet)
            return False, unb, t_ph, O.iter - it0, deleted
        if t_ph >= t_cap:
            return True, unb, t_ph, O.iter - it0, deleted


def bead_array():
    return [(b.state.pos[0], b.state.pos[1], b.state.pos[2], b.shape.radius)
            for b in O.bodies if isinstance(b.shape, Sphere)]


def write_csv(path, rows):
    with open(path, "w") as f:
        f.write("x,y,z,r\n")
        for x, y, z, r in rows:
            f.write("%.9e,%.9e,%.9e,%.9e\n" % (x, y, z, r))


def lsq_slope(xs, zs):
    n = len(xs)
    if n < 2:
        return float("nan"), float("nan")
    mx, mz = sum(xs) / n, sum(zs) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    sxz = sum((x - mx) * (z - mz) for x, z in zip(xs, zs))
    if sxx == 0:
        return float("nan"), float("nan")
    a = sxz / sxx
    ss_res = sum((z - (mz + a * (x - mx))) ** 2 for x, z in zip(xs, zs))
    ss_tot = sum((z - mz) ** 2 for z in zs)
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
    return a, r2


def measure(rows, bin_w=D, lo=0.15, hi=0.85):
    """cases.md measurement: surface height per x bin (width one diameter) = highest z+r;
    floor at z=0; H = highest surface point; flanks left/right of the peak; least-squares line
    through the surface points with lo*H <= h <= hi*H; angle = atan(|slope|)."""
    top = {}
    for x, y, z, r in rows:
        k = int(math.floor(x / bin_w))
        h = z + r
        if k not in top or h > top[k]:
            top[k] = h
    ks = sorted(top)
    xsurf = [(k + 0.5) * bin_w for k in ks]
    hsurf = [top[k] for k in ks]
    ipk = max(range(len(hsurf)), key=lambda i: hsurf[i])
    H, xpk = hsurf[ipk], xsurf[ipk]
    out = {"H": H, "x_peak": xpk, "profile_x": xsurf, "profile_h": hsurf}
    for side, sel in (("left", lambda x: x < xpk), ("right", lambda x: x > xpk)):
        pts = [(x, h) for x, h in zip(xsurf, hsurf) if sel(x) and lo * H <= h <= hi * H]
        a, r2 = lsq_slope([p[0] for p in pts], [p[1] for p in pts])
        out[side] = {"angle_deg": math.degrees(math.atan(abs(a))) if a == a else float("nan"),
                     "slope": a, "r2": r2, "n_points": len(pts),
                     "x_range": [min(p[0] for p in pts), max(p[0] for p in pts)] if pts else None}
    out["mean_angle_deg"] = 0.5 * (out["left"]["angle_deg"] + out["right"]["angle_deg"])
    return out


# ---------------------------------------------------------------- run
wall0 = time.time()
print("seed %d: %d beads, dt = %.4e s" % (SEED, N, O.dt))

cap1, unb1, t1, n1, del1 = run_until_stable(SETTLE_CAP, "settle", MIN_SETTLE_T)
vmax1, ek1 = bead_motion()
mov1 = moving_beads()
settled = bead_array()
write_csv(os.path.join(OUTDIR, tag + "_settled.csv"), settled)
fill_top = max(z + r for x, y, z, r in settled)
print("settled: t=%.4f s steps=%d unb=%.4g capped=%s, fill top %.2f mm, vmax %.3g m/s"
      % (t1, n1, unb1, cap1, fill_top / mm, vmax1))

O.bodies.erase(xwall0)
O.bodies.erase(xwall1)
t_removed = O.time

cap2, unb2, t2, n2, del2 = run_until_stable(RUN_CAP, "collapse")
vmax2, ek2 = bead_motion()
mov2 = moving_beads()
final = bead_array()
wall_s = time.time() - wall0
write_csv(os.path.join(OUTDIR, tag + "_final.csv"), final)

m = measure(final)
print("final: t=%.4f s steps=%d unb=%.4g capped=%s, deleted %d, vmax %.3g m/s" % (t2, n2, unb2, cap2, del2, vmax2))
print("H=%.2f mm, left %.2f deg, right %.2f deg, mean %.2f deg, wall %.1f s"
      % (m["H"] / mm, m["left"]["angle_deg"], m["right"]["angle_deg"], m["mean_angle_deg"], wall_s))

res = {
    "case": "repose", "code": "YADE " + (yade.config.version if hasattr(yade, "config") else "?"),
    "seed": SEED, "n_beads_initial": N, "n_beads_final": len(final),
    "dt": O.dt, "dt_factor": DT_FACTOR,
    "settle": {"steps": n1, "sim_time": t1, "unbalanced": unb1, "cap_hit": cap1, "cap": SETTLE_CAP,
               "deleted": del1, "fill_top_z": fill_top, "min_time_guard": MIN_SETTLE_T,
               "max_speed_at_stop": vmax1, "kinetic_energy_at_stop": ek1, "moving_at_stop": mov1},
    "collapse": {"steps": n2, "sim_time": t2, "unbalanced": unb2, "cap_hit": cap2, "cap": RUN_CAP,
                 "deleted": del2, "t_walls_removed": t_removed,
                 "max_speed_at_stop": vmax2, "kinetic_energy_at_stop": ek2, "moving_at_stop": mov2},
    "total_steps": O.iter, "total_sim_time": O.time, "wall_time_s": wall_s,
    "H": m["H"], "x_peak": m["x_peak"],
    "angle_left_deg": m["left"]["angle_deg"], "angle_right_deg": m["right"]["angle_deg"],
    "angle_mean_deg": m["mean_angle_deg"],
    "fit_left": m["left"], "fit_right": m["right"],
    "profile": {"bin_width": D, "x": m["profile_x"], "h": m["profile_h"]},
}
if EXTRA_T > 0:
    t_e0, it_e0 = O.time, O.iter
    deleted_e = 0
    while O.time - t_e0 < EXTRA_T:
        O.run(CHECK_EVERY, True)
        deleted_e += remove_lost()
        vmax, ek = bead_motion()
        log_rows.append(("extra", O.time, O.iter, utils.unbalancedForce(), vmax, ek, n_beads()))
    rows_e = bead_array()
    write_csv(os.path.join(OUTDIR, tag + "_final_extra.csv"), rows_e)
    me = measure(rows_e)
    vmax_e, ek_e = bead_motion()
    res["after_extra"] = {"extra_sim_time": O.time - t_e0, "extra_steps": O.iter - it_e0,
                          "unbalanced": utils.unbalancedForce(), "max_speed": vmax_e, "kinetic_energy": ek_e,
                          "moving": moving_beads(), "deleted": deleted_e, "n_beads": len(rows_e),
                          "H": me["H"], "angle_left_deg": me["left"]["angle_deg"],
                          "angle_right_deg": me["right"]["angle_deg"], "angle_mean_deg": me["mean_angle_deg"],
                          "fit_left": me["left"], "fit_right": me["right"]}
    res["wall_time_incl_extra_s"] = time.time() - wall0
    print("after %.2f s more: H=%.2f mm, left %.2f, right %.2f, mean %.2f deg, vmax %.3g m/s"
          % (O.time - t_e0, me["H"] / mm, me["left"]["angle_deg"], me["right"]["angle_deg"],
             me["mean_angle_deg"], vmax_e))

with open(os.path.join(OUTDIR, tag + ".json"), "w") as f:
    json.dump(res, f, indent=1)
with open(os.path.join(OUTDIR, tag + "_log.csv"), "w") as f:
    f.write("phase,time,step,unbalanced,max_speed,kinetic_energy,n_beads\n")
    for row in log_rows:
        f.write("%s,%.6f,%d,%.6g,%.6g,%.6g,%d\n" % row)
print("written", os.path.join(OUTDIR, tag + ".json"))
