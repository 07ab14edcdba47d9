# -*- coding: utf-8 -*-
"""Case 2 `heap` (cases.md) run in YADE 2023.02a, as a reference for the Rust `dem heap`.

Usage (batch, one thread):
    yade -n -j1 -x bench/yade/heap.py TRIAD_FRACTION [SEED] [OUTDIR]

TRIAD_FRACTION  fraction of the spheres that belong to triads, in [0, 1] (default 1)
SEED            seed of the random cloud and of the triad orientations (default 1)
OUTDIR          output directory (default: results/ next to this script)

Environment (all optional):
    N=5000            number of spheres; the pan scales by (N/5000)^(1/3), as `dem heap --particles`
    STOP_ON=ratio     stop test: "ratio" = the unbalanced-force ratio computed in this script
                      (mean over free bodies -- spheres and clumps -- of |contact force + weight|,
                      divided by the mean contact force, as cases.md and the Rust code define it);
                      "yade" = utils.unbalancedForce()
    SETTLE_CAP=3.0    cap on the simulated time of the settling in the closed pan, s
    FLOW_CAP=6.0      cap on the simulated time after the walls are removed, s
    WALL_LIMIT=0      if > 0: stop the flow phase after this many seconds of wall time (reported)
    MEASURE_BIN=...   path of the heap_metrics example binary (default: target/release/examples/
                      heap_metrics of this repository); the final CSV is measured with it

Writes OUTDIR/heap_f<F>_seed<SEED>.json, _final.csv (x,y,z,r,clump), _settled.csv, _log.csv,
_profile.json (the full profile from our analysis code).
"""
import sys, os, math, json, time, random, subprocess

from yade import utils

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
from flow_common import (MU, PHI_WALL, DAMPING, DT_FACTOR, UNB_TOL, CHECK_EVERY, cohfrict,  # noqa: E402
                         engines)

# ---------------------------------------------------------------- arguments
args = [a for a in sys.argv[1:]]
TRIAD_FRACTION = float(args[0]) if len(args) > 0 else 1.0
SEED = int(args[1]) if len(args) > 1 else 1
here = os.path.dirname(os.path.abspath(sys.argv[0]))
repo = os.path.abspath(os.path.join(here, "..", ".."))
OUTDIR = args[2] if len(args) > 2 else os.path.join(here, "results")
os.makedirs(OUTDIR, exist_ok=True)
N = int(os.environ.get("N", "5000"))
tag = "heap_f%g_seed%d" % (TRIAD_FRACTION, SEED) + ("" if N == 5000 else "_n%d" % N)
STOP_ON = os.environ.get("STOP_ON", "ratio")
WALL_LIMIT = float(os.environ.get("WALL_LIMIT", "0"))

# ---------------------------------------------------------------- inputs (cases.md case 2 = `dem config heap`)
mm = 1e-3
D = 2 * mm
R = D / 2
scale = (N / 5000.0) ** (1.0 / 3.0)
SIDE = 40 * mm * scale                        # square pan x, y in [0, SIDE]
PAN_H = 60 * mm * scale                       # nominal pan height
FILL_H = 120 * mm * scale                     # the cloud is placed in [0, SIDE]^2 x [0, FILL_H]
WALL_TOP = max(FILL_H, PAN_H)                 # the side walls reach the top of the fill region
FLOOR_HALF = 150 * mm                         # floor box: x, y in SIDE/2 -+ 150 mm (Rust: infinite plane)
T = 1 * mm                                    # half-thickness of the wall boxes

SETTLE_CAP = float(os.environ.get("SETTLE_CAP", "3.0"))
FLOW_CAP = float(os.environ.get("FLOW_CAP", "6.0"))
Z_LOST = -5 * mm                              # spheres below this have fallen off the floor (counted)

# ---------------------------------------------------------------- materials
grainMat = cohfrict(math.atan(MU), "grain")
wallMat = cohfrict(PHI_WALL, "wall")

# ---------------------------------------------------------------- walls (thin fixed boxes)
c = 0.5 * SIDE
zc, zh = 0.5 * WALL_TOP, 0.5 * WALL_TOP
floor_id = O.bodies.append(utils.box(center=(c, c, -T), extents=(FLOOR_HALF, FLOOR_HALF, T),
                                     fixed=True, material=wallMat))
# inner faces at x = 0, x = SIDE, y = 0, y = SIDE; each box runs 2 mm past the corners so they close
side_ids = [
    O.bodies.append(utils.box(center=(-T, c, zc), extents=(T, c + 2 * T, zh), fixed=True, material=wallMat)),
    O.bodies.append(utils.box(center=(SIDE + T, c, zc), extents=(T, c + 2 * T, zh), fixed=True, material=wallMat)),
    O.bodies.append(utils.box(center=(c, -T, zc), extents=(c + 2 * T, T, zh), fixed=True, material=wallMat)),
    O.bodies.append(utils.box(center=(c, SIDE + T, zc), extents=(c + 2 * T, T, zh), fixed=True, material=wallMat)),
]

# ---------------------------------------------------------------- grains: random non-overlapping cloud
# Same recipe as dem-packing (split_into_bodies + cloud): round(f N / 3) triads (at most N // 3), the
# rest single spheres; bodies placed largest first (triads, then spheres) at uniformly random
# centres (centroid drawn in the box shrunk by R), triads with a uniformly random orientation; a
# body is accepted if every member lies fully inside the box and overlaps nothing placed; up to
# 5000 tries per body. The random numbers come from Python's generator, so the cloud is not the
# Rust one, only drawn the same way.
rng = random.Random(SEED)
n_triads = min(int(math.floor(TRIAD_FRACTION * N / 3.0 + 0.5)), N // 3)
n_single = N - 3 * n_triads
RC = D / math.sqrt(3.0)                       # centroid-to-member distance of a triad (side D)


def random_rotation():
    """A uniformly random rotation as a 3x3 matrix (Shoemake's quaternion)."""
    u1, u2, u3 = rng.random(), rng.random(), rng.random()
    a, b = math.sqrt(1 - u1), math.sqrt(u1)
    w, x, y, z = a * math.sin(2 * math.pi * u2), a * math.cos(2 * math.pi * u2), \
        b * math.sin(2 * math.pi * u3), b * math.cos(2 * math.pi * u3)
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


cells = {}
CELL = D


def cell_of(p):
    return (int(math.floor(p[0] / CELL)), int(math.floor(p[1] / CELL)), int(math.floor(p[2] / CELL)))


def is_free(p):
    i, j, k = cell_of(p)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            for dk in (-1, 0, 1):
                for q in cells.get((i + di, j + dj, k + dk), ()):
                    if (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2 < D * D:
                        return False
    return True


def inside(p):
    return R <= p[0] <= SIDE - R and R <= p[1] <= SIDE - R and R <= p[2] <= FILL_H - R


def random_center():
    return (rng.uniform(R, SIDE - R), rng.uniform(R, SIDE - R), rng.uniform(R, FILL_H - R))


placed = []                                    # (list of member centres, is_triad)
for body in range(n_triads + n_single):
    triad = body < n_triads
    for attempt in range(5000):
        cen = random_center()
        if triad:
            m = random_rotation()
            members = []
            for ang in (0.0, 2 * math.pi / 3, 4 * math.pi / 3):
                lx, ly = RC * math.cos(ang), RC * math.sin(ang)
                members.append(tuple(cen[k] + m[k][0] * lx + m[k][1] * ly for k in range(3)))
        else:
            members = [cen]
        if all(inside(p) and is_free(p) for p in members):
            for p in members:
                cells.setdefault(cell_of(p), []).append(p)
            placed.append((members, triad))
            break
    else:
        raise RuntimeError("cloud too dense: placed %d of %d bodies" % (len(placed), n_triads + n_single))

clump_ids, single_ids = [], []
for members, triad in placed:
    if triad:
        cid, mids = O.bodies.appendClumped([utils.sphere(p, R, material=grainMat) for p in members])
        clump_ids.append(cid)
    else:
        single_ids.append(O.bodies.append(utils.sphere(members[0], R, material=grainMat)))

# ---------------------------------------------------------------- engines (as bench/yade/repose.py)
O.engines = engines()
O.dt = DT_FACTOR * utils.PWaveTimeStep()
G = Vector3(0, 0, -9.81)

# ---------------------------------------------------------------- helpers
free_bodies = [(i, []) for i in single_ids] + [(cid, [m for m in O.bodies[cid].shape.members.keys()])
                                               for cid in clump_ids]
log_rows = []


def unbalanced_ratio():
    """mean over free bodies (single spheres and clumps) of |sum of contact forces + m g| divided
    by the mean |normal + shear force| over the real interactions (cases.md / the Rust code)."""
    s = 0.0
    for bid, members in free_bodies:
        f = Vector3(0, 0, 0)
        if members:
            for mid in members:
                f += O.forces.f(mid)
        else:
            f += O.forces.f(bid)
        s += (f + O.bodies[bid].state.mass * G).norm()
    fc, nc = 0.0, 0
    for i in O.interactions:
        if i.isReal:
            fc += (i.phys.normalForce + i.phys.shearForce).norm()
            nc += 1
    if nc == 0 or fc == 0.0:
        return float("inf")
    return (s / len(free_bodies)) / (fc / nc)


def motion():
    """max speed of a free body (m/s) and kinetic energy (J, translational + rotational)."""
    vmax, ek = 0.0, 0.0
    for bid, _ in free_bodies:
        st = O.bodies[bid].state
        v = st.vel.norm()
        vmax = max(vmax, v)
        w = st.angVel
        # principal inertia in the body frame; angular velocity rotated there
        wl = st.ori.conjugate() * w
        ek += 0.5 * st.mass * v * v + 0.5 * (st.inertia[0] * wl[0] ** 2 + st.inertia[1] * wl[1] ** 2
                                             + st.inertia[2] * wl[2] ** 2)
    return vmax, ek


def sphere_rows():
    rows = []
    for b in O.bodies:
        if isinstance(b.shape, Sphere):
            rows.append((b.state.pos[0], b.state.pos[1], b.state.pos[2], b.shape.radius,
                         b.clumpId if b.isClumpMember else -1))
    return rows


def n_lost():
    return sum(1 for b in O.bodies if isinstance(b.shape, Sphere) and b.state.pos[2] < Z_LOST)


def run_until_stable(t_cap, phase, wall_limit=0.0):
    """Run in chunks of CHECK_EVERY steps until the stop ratio < UNB_TOL or the simulated time of
    this phase reaches t_cap (or the wall-time limit). Returns a dict describing the stop."""
    t0, it0, w0 = O.time, O.iter, time.time()
    while True:
        O.run(CHECK_EVERY, True)
        unb_yade = utils.unbalancedForce()
        unb_ratio = unbalanced_ratio()
        t_ph = O.time - t0
        vmax, ek = motion()
        log_rows.append((phase, O.time, O.iter, unb_ratio, unb_yade, vmax, ek))
        unb = unb_ratio if STOP_ON == "ratio" else unb_yade
        if len(log_rows) % 50 == 0:
            print("%s t=%.3f step=%d ratio=%.4g yade=%.4g vmax=%.3g wall=%.0f s"
                  % (phase, t_ph, O.iter, unb_ratio, unb_yade, vmax, time.time() - w0))
            sys.stdout.flush()
        reason = None
        if unb == unb and unb < UNB_TOL:           # unb == unb rejects NaN
            reason = "unbalanced_force"
        elif t_ph >= t_cap:
            reason = "sim_time_cap"
        elif wall_limit > 0 and time.time() - w0 >= wall_limit:
            reason = "wall_time_limit"
        if reason:
            return {"stop_reason": reason, "settled": reason == "unbalanced_force", "sim_time": t_ph,
                    "steps": O.iter - it0, "ratio_at_stop": unb_ratio, "yade_unbalanced_at_stop": unb_yade,
                    "max_speed_at_stop": vmax, "kinetic_energy_at_stop": ek, "wall_time_s": time.time() - w0,
                    "cap_s": t_cap}


def write_csv(path, rows):
    with open(path, "w") as f:
        f.write("x,y,z,r,clump\n")
        for x, y, z, r, cl in rows:
            f.write("%.9e,%.9e,%.9e,%.9e,%d\n" % (x, y, z, r, cl))


def measure_py(rows, bin_w=D, lo=0.15, hi=0.85):
    """Independent check of H, R_b and the cone angle, written here from cases.md (the shape fit
    is left to our analysis code): axis through the volume-weighted centroid (one size: the mean),
    bins of one diameter in r; surface point = top z + r of the highest grain of the annulus, at
    its r; H = the highest; R_b = where h first falls below 1.05 d beyond the peak (linear between
    the last point above and the centre of the first annulus below); cone = least-squares line
    through the points between peak and R_b with lo H <= h <= hi H."""
    n = len(rows)
    ax, ay = sum(r[0] for r in rows) / n, sum(r[1] for r in rows) / n
    nb = int(max(math.hypot(x - ax, y - ay) for x, y, z, r, cl in rows) / bin_w) + 2
    top = [None] * nb
    for x, y, z, r, cl in rows:
        rr = math.hypot(x - ax, y - ay)
        k = min(int(rr / bin_w), nb - 1)
        if top[k] is None or z + r > top[k][1]:
            top[k] = (rr, z + r)
    pts = [t if t is not None else ((k + 0.5) * bin_w, 0.0) for k, t in enumerate(top)]
    kpk = max((k for k in range(nb) if top[k] is not None), key=lambda k: pts[k][1])
    H, rpk = pts[kpk][1], pts[kpk][0]
    thr = 1.05 * D
    rb = (nb) * bin_w
    for k in range(kpk + 1, nb):
        if pts[k][1] < thr:
            (ra, ha), hb = pts[k - 1], pts[k][1]
            rc = (k + 0.5) * bin_w
            rb = ra + min(max((ha - thr) / (ha - hb), 0.0), 1.0) * (rc - ra) if ha > hb else rc
            break
    band = [(r_, h_) for k, (r_, h_) in enumerate(pts)
            if top[k] is not None and rpk <= r_ <= rb and lo * H <= h_ <= hi * H]
    ang = float("nan")
    if len(band) >= 3:
        mx = sum(p[0] for p in band) / len(band)
        mh = sum(p[1] for p in band) / len(band)
        sxx = sum((p[0] - mx) ** 2 for p in band)
        sxh = sum((p[0] - mx) * (p[1] - mh) for p in band)
        ang = math.degrees(math.atan(abs(sxh / sxx)))
    return {"H": H, "base_radius": rb, "cone_angle_deg": ang, "cone_points": len(band), "axis_xy": [ax, ay],
            "profile_r": [p[0] for p in pts], "profile_h": [p[1] for p in pts]}


# ---------------------------------------------------------------- run
wall0 = time.time()
print("%s: %d spheres (%d triads, %d single), pan %.1f mm, fill region %.1f mm high, dt = %.4e s, stop on %s"
      % (tag, N, n_triads, n_single, SIDE / mm, FILL_H / mm, O.dt, STOP_ON))
sys.stdout.flush()

settle = run_until_stable(SETTLE_CAP, "settle")
settled = sphere_rows()
write_csv(os.path.join(OUTDIR, tag + "_settled.csv"), settled)
settle["fill_top_z"] = max(z + r for x, y, z, r, cl in settled)
print("settled:", {k: v for k, v in settle.items()})
sys.stdout.flush()

for w in side_ids:
    O.bodies.erase(w)

flow_wall_limit = max(0.0, WALL_LIMIT - (time.time() - wall0)) if WALL_LIMIT > 0 else 0.0
flow = run_until_stable(FLOW_CAP, "slump", flow_wall_limit if WALL_LIMIT > 0 else 0.0)
final = sphere_rows()
wall_s = time.time() - wall0
flow["lost_below_floor"] = n_lost()
print("slump:", flow)
final_csv = os.path.join(OUTDIR, tag + "_final.csv")
write_csv(final_csv, final)

mpy = measure_py(final)
res = {
    "case": "heap", "code": "YADE " + (yade.config.version if hasattr(yade, "config") else "?"),
    "triad_fraction": TRIAD_FRACTION, "seed": SEED, "spheres": len(final), "clumps": len(clump_ids),
    "single_spheres": len(single_ids), "stop_on": STOP_ON, "unbalanced_tol": UNB_TOL,
    "check_every": CHECK_EVERY, "dt": O.dt, "dt_factor": DT_FACTOR,
    "pan_side": SIDE, "pan_height": PAN_H, "fill_height": FILL_H, "wall_top": WALL_TOP,
    "settle": settle, "slump": flow, "settled": settle["settled"] and flow["settled"],
    "total_steps": O.iter, "total_sim_time": O.time, "wall_time_s": wall_s,
    "measure_py": mpy,
}

bin_path = os.environ.get("MEASURE_BIN", os.path.join(repo, "target", "release", "examples", "heap_metrics"))
if os.path.exists(bin_path):
    try:
        out = subprocess.run([bin_path, final_csv, repr(D), os.path.join(OUTDIR, tag + "_profile.json")],
                             capture_output=True, text=True, check=True).stdout
        res["measure"] = json.loads(out)
    except Exception as e:                      # keep the run's results even if the measure fails
        res["measure_error"] = str(e)
else:
    res["measure_error"] = "no %s: run it on %s by hand" % (bin_path, final_csv)

with open(os.path.join(OUTDIR, tag + ".json"), "w") as f:
    json.dump(res, f, indent=1)
with open(os.path.join(OUTDIR, tag + "_log.csv"), "w") as f:
    f.write("phase,time,step,unbalanced_ratio,yade_unbalanced,max_speed,kinetic_energy\n")
    for row in log_rows:
        f.write("%s,%.6f,%d,%.6g,%.6g,%.6g,%.6g\n" % row)
m = res.get("measure", {})
print("RESULT %s: H=%.2f mm (py %.2f), Rb=%.2f mm, cone %.2f deg (py %.2f), n=%s R2=%s, steps %d, sim %.3f s, wall %.0f s"
      % (tag, m.get("height_m", float("nan")) / mm, mpy["H"] / mm, m.get("base_radius_m", float("nan")) / mm,
         m.get("slope_angle_deg") or float("nan"), mpy["cone_angle_deg"], m.get("exponent"), m.get("r2"),
         O.iter, O.time, wall_s))
print("written", os.path.join(OUTDIR, tag + ".json"))
