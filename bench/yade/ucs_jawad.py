# -*- coding: utf-8 -*-
"""Case 3 `ucs`, preset `jawad` (cases.md) run in YADE 2023.02a on a packing made by our tool.

Usage (batch, one thread):
    yade -n -j1 -x bench/yade/ucs_jawad.py PACKING_CSV [OUTDIR]

PACKING_CSV  id,x,y,z,r,clump file written by `dem pack` (default /tmp/jawad_pack/packing.csv)
OUTDIR       output directory (default: results/ next to this script)

Environment:
    WALL_LIMIT  wall-clock budget in s (default: none). When it is reached the run stops
                cleanly and writes what it has, flagged "stopped_by": "wall_limit".

Writes OUTDIR/ucs_jawad_curve.csv     strain,stress_pa,broken_bonds (+ diagnostic columns)
       OUTDIR/ucs_jawad.json          peak, strain at peak, initial modulus, bonds, steps, times
       OUTDIR/ucs_jawad_stand_log.csv standing phase: t, step, unbalanced, floor force / weight, top z
       OUTDIR/ucs_jawad_progress.txt  one line per record (for polling a background run)
"""
import sys, os, math, json, time

from yade import utils

# ---------------------------------------------------------------- arguments
args = [a for a in sys.argv[1:]]
PACK = args[0] if len(args) > 0 else "/tmp/jawad_pack/packing.csv"
here = os.path.dirname(os.path.abspath(sys.argv[0]))
OUTDIR = args[1] if len(args) > 1 else os.path.join(here, "results")
os.makedirs(OUTDIR, exist_ok=True)
WALL_LIMIT = float(os.environ.get("WALL_LIMIT", "0")) or float("inf")
# Optional stricter standing test (default 0 = off, i.e. the brief's test only): also require the
# speed of the column top (change of the highest sphere top over one check) below TOP_VEL_TOL x the
# platen speed, over the last check and over the last 10 checks. The default test alone accepts a column still bouncing after the pre-stress release.
TOP_VEL_TOL = float(os.environ.get("TOP_VEL_TOL", "0"))
tag = "ucs_jawad" + os.environ.get("TAG_SUFFIX", "")

# ---------------------------------------------------------------- inputs (cases.md, case 3 jawad)
D_SAMPLE = 0.037
AREA = math.pi * D_SAMPLE ** 2 / 4
E = 17e6
NU = 0.4                      # ks/kn ratio (YADE semantics)
RHO = 2500.0
MU = 0.4
BETA = 0.5                    # alphaKr (and alphaKtw)
ETA = 0.15                    # etaRoll (and etaTwist)
CN = 3e5                      # normal cohesion, Pa
CS = 9e6                      # shear cohesion, Pa
DAMPING = 0.4
DT_FACTOR = 0.5
G = 9.81

STAND_CAP = 0.5               # s simulated, standing phase
UNB_TOL = 0.01
FLOOR_TOL = 0.05              # floor force within 5 % of the column weight
CHECK_EVERY = 100             # steps between checks / records
STRAIN_RATE = 0.5             # 1/s
GAP_FACTOR = 0.05             # platen starts 0.05 d above the highest sphere top
MAX_STRAIN = 0.10
DROP = 0.5                    # stop when stress < DROP * peak after the peak ...
MIN_STRAIN_STOP = 0.005       # ... but only past this strain
T_BOX = 2e-3                  # half-thickness of the platen boxes
HALF_W = 0.05                 # half-width of the platen boxes (sample radius 18.5 mm)

wall0 = time.time()

# ---------------------------------------------------------------- materials
sandMat = O.materials.append(CohFrictMat(
    young=E, poisson=NU, density=RHO, frictionAngle=math.atan(MU),
    etaRoll=ETA, alphaKr=BETA, etaTwist=ETA, alphaKtw=BETA, momentRotationLaw=True,
    isCohesive=True, normalCohesion=CN, shearCohesion=CS, fragile=True, label="sand"))
platenMat = O.materials.append(CohFrictMat(
    young=E, poisson=NU, density=RHO, frictionAngle=math.atan(MU),
    etaRoll=ETA, alphaKr=BETA, etaTwist=ETA, alphaKtw=BETA, momentRotationLaw=True,
    isCohesive=False, normalCohesion=0.0, shearCohesion=0.0, fragile=True, label="platen"))

# ---------------------------------------------------------------- spheres from our packing
rows = []
with open(PACK) as f:
    hdr = f.readline().strip().split(",")
    ix, iy, iz, ir = (hdr.index(k) for k in ("x", "y", "z", "r"))
    for line in f:
        p = line.strip().split(",")
        if len(p) < 4:
            continue
        rows.append((float(p[ix]), float(p[iy]), float(p[iz]), float(p[ir])))
sphere_ids = [O.bodies.append(utils.sphere((x, y, z), r, material=sandMat)) for x, y, z, r in rows]
sid = set(sphere_ids)
d_mean = 2.0 * sum(r for _, _, _, r in rows) / len(rows)
mass = sum(O.bodies[i].state.mass for i in sphere_ids)
weight = mass * G

floor_id = O.bodies.append(utils.box(center=(0, 0, -T_BOX), extents=(HALF_W, HALF_W, T_BOX),
                                     fixed=True, material=platenMat))

# ---------------------------------------------------------------- engines
ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=False, setCohesionOnNewContacts=False)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Box_Sphere_ScGeom6D()],
        [ip2],
        [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(always_use_moment_law=True, useIncrementalForm=True)],
    ),
    NewtonIntegrator(damping=DAMPING, gravity=(0, 0, -G)),
]
O.dt = DT_FACTOR * utils.PWaveTimeStep()

print("%d spheres, d = %.4f mm, column weight %.4f N, dt = %.4e s" % (len(rows), d_mean * 1e3, weight, O.dt))


# ---------------------------------------------------------------- helpers
def top_z():
    return max(O.bodies[i].state.pos[2] + O.bodies[i].shape.radius for i in sphere_ids)


def ss_contacts():
    n = 0
    for I in O.interactions:
        if I.isReal and I.id1 in sid and I.id2 in sid:
            n += 1
    return n


def bonded_pairs():
    """set of (id1,id2) sphere-sphere interactions that currently carry an intact bond"""
    s = set()
    for I in O.interactions:
        if I.isReal and I.id1 in sid and I.id2 in sid and not I.phys.cohesionBroken:
            s.add((I.id1, I.id2))
    return s


def floor_load():
    return -O.forces.f(floor_id)[2]


# ---------------------------------------------------------------- 1. contacts, then cementation
O.run(1, True)                               # creates the interactions of the packing's overlaps
n_contacts_ss = ss_contacts()
ip2.setCohesionNow = True                     # bond every existing sphere-sphere contact
O.run(1, True)
ip2.setCohesionNow = False                    # (YADE also resets it by itself after one step)
bonds0 = bonded_pairs()
n_bonds0 = len(bonds0)
print("sphere-sphere contacts %d, bonds %d" % (n_contacts_ss, n_bonds0))

# ---------------------------------------------------------------- 2. stand under gravity
h_initial = top_z()
stand_log = []
t0, it0 = O.time, O.iter
stand_capped = False
stopped_by = None
V_PLATEN = STRAIN_RATE * h_initial           # only for the optional TOP_VEL_TOL test
ztop_prev = h_initial
top_speed = float("nan")
while True:
    O.run(CHECK_EVERY, True)
    unb = utils.unbalancedForce()
    fl = floor_load()
    ztop = top_z()
    top_speed = abs(ztop - ztop_prev) / (CHECK_EVERY * O.dt)
    ztop_prev = ztop
    if len(stand_log) >= 10:                  # also over the last 10 checks (a bounce's turning point)
        top_speed = max(top_speed, abs(ztop - stand_log[-10][4]) / (10 * CHECK_EVERY * O.dt))
    else:
        top_speed = max(top_speed, float("inf"))
    stand_log.append((O.time - t0, O.iter, unb, fl / weight, ztop, len(bonded_pairs()) if len(stand_log) % 10 == 0 else -1))
    if unb == unb and unb < UNB_TOL and abs(fl / weight - 1.0) < FLOOR_TOL and \
            (TOP_VEL_TOL <= 0 or top_speed < TOP_VEL_TOL * V_PLATEN):
        break
    if O.time - t0 >= STAND_CAP:
        stand_capped = True
        break
    if time.time() - wall0 > WALL_LIMIT:
        stopped_by = "wall_limit (standing)"
        break
stand_steps, stand_time = O.iter - it0, O.time - t0
H0 = top_z()                                  # floor top face is at z = 0
bonds_after_stand = len(bonded_pairs())
print("stood: t=%.4f s, steps=%d, unb=%.4g, floor/weight=%.4f, capped=%s, H %.5f -> %.5f m (%.3f %%), bonds %d"
      % (stand_time, stand_steps, unb, fl / weight, stand_capped, h_initial, H0,
         100 * (h_initial - H0) / h_initial, bonds_after_stand))
with open(os.path.join(OUTDIR, tag + "_stand_log.csv"), "w") as f:
    f.write("t,step,unbalanced,floor_over_weight,top_z,bonds\n")
    for r in stand_log:
        f.write("%.6f,%d,%.6g,%.6g,%.9e,%d\n" % r)

# ---------------------------------------------------------------- 3. compression
V = STRAIN_RATE * H0
gap = GAP_FACTOR * d_mean
top_id = O.bodies.append(utils.box(center=(0, 0, H0 + gap + T_BOX), extents=(HALF_W, HALF_W, T_BOX),
                                   fixed=True, material=platenMat))
O.bodies[top_id].state.vel = Vector3(0, 0, -V)


def top_load():
    return O.forces.f(top_id)[2]


def platen_z():
    return O.bodies[top_id].state.pos[2] - T_BOX


# approach: one step at a time until the platen first carries a force
it_c0 = O.iter
approach_steps = 0
while top_load() <= 0:
    O.run(1, True)
    approach_steps += 1
    if approach_steps > 100000 or time.time() - wall0 > WALL_LIMIT:
        stopped_by = stopped_by or "no_contact"
        break
z_contact = platen_z()
t_contact = O.time
print("platen touches after %d steps, z=%.6f m (H0 %.6f)" % (approach_steps, z_contact, H0))

curve = []                 # strain, stress, broken, top, bottom, n_bonded, n_contacts, mean_fn, step, t
prog = open(os.path.join(OUTDIR, tag + "_progress.txt"), "w")
curve_f = open(os.path.join(OUTDIR, tag + "_curve.csv"), "w")
curve_f.write("strain,stress_pa,broken_bonds,top_force_n,bottom_force_n,bonds_intact,broken_tensile_or_separated,"
              "broken_shear_kept,contacts_ss,mean_normal_force_n,step,time_s\n")


def record():
    top, bot = top_load(), floor_load()
    strain = (z_contact - platen_z()) / H0
    stress = 0.5 * (top + bot) / AREA
    now = set()
    kept_broken = 0
    nc, fsum = 0, 0.0
    for I in O.interactions:
        if I.isReal and I.id1 in sid and I.id2 in sid:
            nc += 1
            fsum += abs(I.phys.normalForce.norm())
            if not I.phys.cohesionBroken:
                now.add((I.id1, I.id2))
            elif (I.id1, I.id2) in bonds0:
                kept_broken += 1
    intact = len(bonds0 & now)
    broken = n_bonds0 - intact
    row = (strain, stress, broken, top, bot, intact, broken - kept_broken, kept_broken, nc,
           fsum / nc if nc else 0.0, O.iter, O.time)
    curve.append(row)
    curve_f.write("%.8e,%.8e,%d,%.6e,%.6e,%d,%d,%d,%d,%.6e,%d,%.8e\n" % row)
    curve_f.flush()
    prog.write("wall %.0f s  step %d  strain %.5f  stress %.1f Pa  broken %d\n" % (time.time() - wall0, O.iter, strain, stress, broken))
    prog.flush()
    return strain, stress


peak, peak_strain = 0.0, 0.0
stop_reason = None
if stopped_by is None:
    record()
    while True:
        O.run(CHECK_EVERY, True)
        strain, stress = record()
        if stress > peak:
            peak, peak_strain = stress, strain
        if strain > MIN_STRAIN_STOP and strain > peak_strain and stress < DROP * peak:
            stop_reason = "post_peak_drop"
            break
        if strain >= MAX_STRAIN:
            stop_reason = "max_strain"
            break
        if time.time() - wall0 > WALL_LIMIT:
            stop_reason = "wall_limit"
            break
curve_f.close()
wall_s = time.time() - wall0

# ---------------------------------------------------------------- initial modulus: LSQ over 0-30 % of peak
def lsq_slope(xs, ys):
    n = len(xs)
    if n < 2:
        return float("nan")
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx == 0:
        return float("nan")
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


pre = []
for r in curve:
    if r[0] > peak_strain:
        break
    if r[1] <= 0.3 * peak:
        pre.append(r)
E_init = lsq_slope([r[0] for r in pre], [r[1] for r in pre])
last = curve[-1] if curve else None
ipk = max(range(len(curve)), key=lambda i: curve[i][1]) if curve else None
res = {
    "case": "ucs", "preset": "jawad", "code": "YADE 2023.02a",
    # The file's name only: where it lay on the machine that ran this is not a result.
    "packing": os.path.basename(PACK),
    "n_spheres": len(rows), "d_mean_m": d_mean, "column_mass_kg": mass, "dt": O.dt, "dt_factor": DT_FACTOR,
    "sphere_sphere_contacts_after_step1": n_contacts_ss,
    "bonds_initial": n_bonds0, "bonds_after_standing": bonds_after_stand,
    "stand": {"steps": stand_steps, "sim_time": stand_time, "cap": STAND_CAP, "cap_hit": stand_capped,
              "unbalanced": unb, "floor_over_weight": fl / weight, "top_vel_tol": TOP_VEL_TOL,
              "top_speed_at_stop_m_s": top_speed,
              "height_before_m": h_initial, "H0_m": H0, "height_loss_rel": (h_initial - H0) / h_initial},
    "platen": {"velocity_m_s": V, "strain_rate": STRAIN_RATE, "start_gap_m": gap, "approach_steps": approach_steps,
               "z_contact_m": z_contact, "t_contact": t_contact,
               "note": "strain = (z_contact - z_platen)/H0_m; z_contact is the column height when the platen first touches"},
    "peak_stress_pa": peak, "strain_at_peak": peak_strain,
    "initial_modulus_pa": E_init, "initial_modulus_points": len(pre),
    "bonds_broken_at_peak": curve[ipk][2] if curve else None,
    "bonds_broken_final": last[2] if last else None,
    "bonds_broken_final_tensile_or_separated": last[6] if last else None,
    "bonds_broken_final_shear_kept": last[7] if last else None,
    "final_strain": last[0] if last else None, "final_stress_pa": last[1] if last else None,
    "stop_reason": stop_reason or stopped_by, "records": len(curve),
    "compression_steps": O.iter - it_c0, "total_steps": O.iter, "total_sim_time": O.time,
    "wall_time_s": wall_s,
}
with open(os.path.join(OUTDIR, tag + ".json"), "w") as f:
    json.dump(res, f, indent=1)
prog.write("DONE %s\n" % json.dumps({k: res[k] for k in ("peak_stress_pa", "strain_at_peak", "initial_modulus_pa",
                                                           "bonds_initial", "bonds_broken_final", "stop_reason",
                                                           "wall_time_s")}))
prog.close()
print("peak %.1f Pa at strain %.5f, E_init %.4g Pa, bonds %d, broken %s, stop %s, wall %.1f s"
      % (peak, peak_strain, E_init, n_bonds0, res["bonds_broken_final"], res["stop_reason"], wall_s))
print("written", os.path.join(OUTDIR, tag + ".json"))
