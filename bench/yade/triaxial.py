# -*- coding: utf-8 -*-
"""Drained triaxial compression (issue 15, item 5) in YADE 2023.02a on the packing of `dem triaxial`.

Usage (batch, one thread, from the repository root):
    yade -n -j1 -x bench/yade/triaxial.py PACKING_CSV [CONFINING_PA] [TAG] [OUTDIR]

PACKING_CSV   id,x,y,z,r,clump file written by `dem triaxial` in its out folder (the box is [0,L]^3)
CONFINING_PA  sigma3, Pa (default 100e3)
TAG           name of the outputs (default triaxial_<N>_<sigma3 in kPa>kPa)
OUTDIR        output directory (default: results/ next to this script)

Environment:
    WALL_LIMIT   wall-clock budget in s (default none): stop cleanly and write what there is
    BOX_L        edge L of the packing box [0,L]^3, m (default 0.035, `dem triaxial`'s size_m)

Writes OUTDIR/<TAG>.csv       one row every 2.5e-4 of axial strain (the columns of our triaxial.csv
                              that YADE gives, then YADE extras)
       OUTDIR/<TAG>.json      peak q (5-row moving mean), strain at peak, eps_v at 2/5/10/15 %,
                              consolidation state, steps, simulated and wall time
       OUTDIR/<TAG>_log.csv   consolidation checks (every 200 steps)

Axes: z is the axial direction, as in `dem triaxial`. In YADE's TriaxialStressController the z walls
are "back" (z-min, our bottom platen) and "front" (z-max, our top platen); goal3 / bit 4 of stressMask
belong to z.
"""
import sys, os, math, json, time

import yade

from yade import utils

args = sys.argv[1:]
if not args:
    raise SystemExit("usage: yade -n -j1 -x bench/yade/triaxial.py PACKING_CSV [CONFINING_PA] [TAG] [OUTDIR]")
PACK = args[0]
SIGMA3 = float(args[1]) if len(args) > 1 else 100e3
here = os.path.dirname(os.path.abspath(sys.argv[0]))
OUTDIR = args[3] if len(args) > 3 else os.path.join(here, "results")
os.makedirs(OUTDIR, exist_ok=True)
WALL_LIMIT = float(os.environ.get("WALL_LIMIT", "0")) or float("inf")

# ---------------------------------------------------------------- protocol (`dem config triaxial`)
E = 17e6                 # Young's modulus of grains and walls, Pa
KS_KN = 0.4              # ks/kn (YADE's CohFrictMat `poisson`)
RHO = 2500.0
MU = 0.4                 # friction coefficient (tan phi)
ETA_ROLL = 0.15          # rolling (and twisting) friction
ALPHA_KR = 0.5           # rolling (and twisting) stiffness coefficient
DAMPING = 0.4
DT_FACTOR = 0.5
TOL = 0.01               # every wall within 1 % of sigma3 ...
UNB_TOL = 0.01           # ... and unbalanced force below this ...
CHECKS = 3               # ... at this many checks in a row
CHECK_EVERY = 200
CONSOLIDATION_CAP = 0.5  # s simulated
STRAIN_RATE = 0.5        # 1/s; top platen speed = rate x H0 (constant)
MAX_STRAIN = 0.15
ROW_STRAIN = 2.5e-4      # axial strain between rows
SERVO_MAX_STEP_RADII = 1e-3   # our servo's speed cap: 1e-3 mean radius per step
SMOOTHING = 5

wall0 = time.time()
cpu0 = time.process_time()

# ---------------------------------------------------------------- spheres
rows = []
with open(PACK) as f:
    hdr = f.readline().strip().split(",")
    ix, iy, iz, ir = (hdr.index(k) for k in ("x", "y", "z", "r"))
    for line in f:
        if line.strip():
            v = line.split(",")
            rows.append((float(v[ix]), float(v[iy]), float(v[iz]), float(v[ir])))
N = len(rows)
L = float(os.environ.get("BOX_L", "0.035"))
reach = (min(min(x - r, y - r, z - r) for x, y, z, r in rows), max(max(x + r, y + r, z + r) for x, y, z, r in rows))
if reach[0] < -0.05 * L or reach[1] > 1.05 * L:
    raise SystemExit("the spheres reach %s: not a packing of the box [0, %g]^3 (set BOX_L)" % (reach, L))
r_mean = sum(r for *_, r in rows) / N
tag = args[2] if len(args) > 2 else "triaxial_%d_%gkPa" % (N, SIGMA3 / 1e3)

grainMat = O.materials.append(CohFrictMat(
    young=E, poisson=KS_KN, density=RHO, frictionAngle=math.atan(MU),
    etaRoll=ETA_ROLL, alphaKr=ALPHA_KR, etaTwist=ETA_ROLL, alphaKtw=ALPHA_KR, momentRotationLaw=True,
    isCohesive=False, normalCohesion=0.0, shearCohesion=0.0, label="grain"))
# Smooth walls: no friction, no rolling or twisting resistance (Ip2 takes the smaller of the two
# frictionAngle and of the two etaRoll*R / etaTwist*R), the grains' stiffness.
wallMat = O.materials.append(CohFrictMat(
    young=E, poisson=KS_KN, density=RHO, frictionAngle=0.0,
    etaRoll=0.0, alphaKr=ALPHA_KR, etaTwist=0.0, alphaKtw=ALPHA_KR, momentRotationLaw=True,
    isCohesive=False, normalCohesion=0.0, shearCohesion=0.0, label="wall"))

# ---------------------------------------------------------------- the cell: six boxes
# Inner faces at the box faces 0 and L. Half-thickness T; each box reaches 2L beyond the cell in
# its two other directions, so that no grain can pass an edge (our walls are unbounded planes).
T = 0.1 * L
EXT = 2.5 * L
c = 0.5 * L
def wall(axis, side):
    center = [c, c, c]
    center[axis] = -T if side == 0 else L + T
    ext = [EXT, EXT, EXT]
    ext[axis] = T
    return O.bodies.append(utils.box(center=tuple(center), extents=tuple(ext), fixed=True,
                                     wire=True, material=wallMat))
ids = {}
for axis, names in ((0, ("left", "right")), (1, ("bottom", "top")), (2, ("back", "front"))):
    for side in (0, 1):
        ids[names[side]] = wall(axis, side)
# faces in our order: x-min, x-max, y-min, y-max, z-min (bottom platen), z-max (top platen)
FACES = [ids["left"], ids["right"], ids["bottom"], ids["top"], ids["back"], ids["front"]]
INWARD = [1, -1, 1, -1, 1, -1]

for x, y, z, r in rows:
    O.bodies.append(utils.sphere((x, y, z), r, material=grainMat))

triax = TriaxialStressController(
    wall_left_id=ids["left"], wall_right_id=ids["right"], wall_bottom_id=ids["bottom"],
    wall_top_id=ids["top"], wall_back_id=ids["back"], wall_front_id=ids["front"],
    thickness=2 * T, internalCompaction=False, stressMask=7,
    goal1=-SIGMA3, goal2=-SIGMA3, goal3=-SIGMA3, label="triax")

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Box_Sphere_ScGeom6D()],
        [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=False, setCohesionOnNewContacts=False)],
        [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(always_use_moment_law=True, useIncrementalForm=True)]),
    triax,
    NewtonIntegrator(damping=DAMPING, gravity=(0, 0, 0)),
]
O.dt = DT_FACTOR * utils.PWaveTimeStep()
# Our servo's cap on wall speed (1e-3 mean radius per step). YADE scales it per axis by
# 3 x edge / (sum of edges), 1 for a cube; everything else of the controller is at its defaults.
triax.max_vel = SERVO_MAX_STEP_RADII * r_mean / O.dt
solid_volume = sum(4.0 / 3.0 * math.pi * r ** 3 for *_, r in rows)


def faces_pos():
    """Inner face coordinates: (xmin, xmax, ymin, ymax, zmin, zmax)."""
    out = []
    for k, b in enumerate(FACES):
        axis = k // 2
        out.append(O.bodies[b].state.pos[axis] + INWARD[k] * T)
    return out


def sizes():
    p = faces_pos()
    return p[1] - p[0], p[3] - p[2], p[5] - p[4]


def stresses():
    """Normal stress on each face over its current area, Pa, compression positive."""
    lx, ly, lz = sizes()
    area = [ly * lz, ly * lz, lx * lz, lx * lz, lx * ly, lx * ly]
    out = []
    for k, b in enumerate(FACES):
        axis = k // 2
        f = O.forces.f(b)[axis]   # force of the grains on the wall
        out.append(-INWARD[k] * f / area[k])
    return out


def wall_error(s):
    return max(abs(v / SIGMA3 - 1.0) for v in s)


def elapsed():
    return time.time() - wall0


# ---------------------------------------------------------------- (1) isotropic consolidation
log = open(os.path.join(OUTDIR, tag + "_log.csv"), "w")
log.write("step,t,unbalanced,max_wall_error,porosity,lx,ly,lz\n")
held = 0
stopped_by = None
t_cons0 = time.time()
while True:
    O.run(CHECK_EVERY, True)
    s = stresses()
    unb = utils.unbalancedForce()
    err = wall_error(s)
    lx, ly, lz = sizes()
    n = 1.0 - solid_volume / (lx * ly * lz)
    log.write("%d,%.6g,%.6g,%.6g,%.6f,%.8g,%.8g,%.8g\n" % (O.iter, O.time, unb, err, n, lx, ly, lz))
    log.flush()
    ok = err < TOL and unb < UNB_TOL
    held = held + 1 if ok else 0
    if held >= CHECKS:
        stopped_by = "criteria"
        break
    if O.time >= CONSOLIDATION_CAP:
        stopped_by = "time_cap"
        break
    if elapsed() > WALL_LIMIT:
        stopped_by = "wall_limit"
        break
log.close()
cons_wall = time.time() - t_cons0
cons_steps = O.iter
lx0, ly0, lz0 = sizes()
H0, V0 = lz0, lx0 * ly0 * lz0
s = stresses()
consolidation = dict(
    steps=cons_steps, time_s=O.time, stopped_by=stopped_by, wall_time_s=cons_wall,
    porosity=1.0 - solid_volume / V0, size_m=[lx0, ly0, lz0], wall_stress_pa=s,
    max_wall_error=wall_error(s), unbalanced=utils.unbalancedForce(),
    mechanical_coordination=utils.avgNumInteractions(skipFree=True))
print("consolidated:", json.dumps(consolidation))

# ---------------------------------------------------------------- (2) axial loading
# Bottom platen (back) fixed; top platen (front) strain-controlled: the controller moves it at
# 0.5 x goal3 x depth, so goal3 = -2 x speed / depth gives the constant speed rate x H0 (goal3
# is reset at every row, as depth shrinks). strainDamping = 0: the speed is set at once, as ours.
speed = STRAIN_RATE * H0
steps_per_row = max(1, int(round(ROW_STRAIN * H0 / (speed * O.dt))))
triax.stressMask = 3
triax.goal1 = triax.goal2 = -SIGMA3
triax.wall_back_activated = False
triax.strainDamping = 0.0
triax.goal3 = -2.0 * speed / lz0

points = []
csvf = open(os.path.join(OUTDIR, tag + ".csv"), "w")
csvf.write("axial_strain,volumetric_strain,sigma1_pa,sigma3_pa,q_pa,p_pa,porosity,"
           "mechanical_coordination,unbalanced,step,t_s,"
           "s_xmin,s_xmax,s_ymin,s_ymax,s_bottom,s_top\n")
t_shear0 = time.time()
shear_stop = None
shear_iter0 = O.iter
while True:
    O.run(steps_per_row, True)
    lx, ly, lz = sizes()
    triax.goal3 = -2.0 * speed / lz
    s = stresses()
    ea = 1.0 - lz / H0
    ev = 1.0 - lx * ly * lz / V0
    s1 = 0.5 * (s[4] + s[5])
    s3 = 0.25 * (s[0] + s[1] + s[2] + s[3])
    row = dict(axial_strain=ea, volumetric_strain=ev, sigma1_pa=s1, sigma3_pa=s3, q_pa=s1 - s3,
               p_pa=(s1 + 2 * s3) / 3, porosity=1.0 - solid_volume / (lx * ly * lz))
    points.append(row)
    zm = utils.avgNumInteractions(skipFree=True)
    csvf.write(",".join("%.9g" % v for v in (
        ea, ev, s1, s3, s1 - s3, row["p_pa"], row["porosity"], zm, utils.unbalancedForce(),
        O.iter, O.time, *s)) + "\n")
    if len(points) % 40 == 0:
        csvf.flush()
        print("eps_a %.4f q %.1f kPa eps_v %.5f  wall %.0f s" % (ea, (s1 - s3) / 1e3, ev, elapsed()))
    if ea >= MAX_STRAIN:
        shear_stop = "max_strain"
        break
    if elapsed() > WALL_LIMIT:
        shear_stop = "wall_limit"
        break
csvf.close()
shear_wall = time.time() - t_shear0


# ---------------------------------------------------------------- figures (as CurveFigures)
def mean(rows, key):
    return sum(r[key] for r in rows) / len(rows)


peak = max((points[k:k + SMOOTHING] for k in range(len(points) - SMOOTHING + 1)),
           key=lambda w: mean(w, "q_pa"))


def ev_at(strain):
    """eps_v at axial strain `strain`, linear between rows (None past the end)."""
    for a, b in zip(points, points[1:]):
        if a["axial_strain"] <= strain <= b["axial_strain"]:
            w = (strain - a["axial_strain"]) / (b["axial_strain"] - a["axial_strain"])
            return a["volumetric_strain"] + w * (b["volumetric_strain"] - a["volumetric_strain"])
    return None


window = 0.03
last = points[-1]["axial_strain"]
tail = [p for p in points if p["axial_strain"] >= last - window]
out = dict(
    code="YADE " + yade.config.version,
    packing=os.path.basename(PACK), particles=N, box_m=L, mean_radius_m=r_mean,
    confining_pa=SIGMA3, dt_s=O.dt, servo_max_vel_m_s=triax.max_vel,
    consolidation=consolidation,
    H0_m=H0, V0_m3=V0, top_speed_m_s=speed, steps_per_row=steps_per_row,
    peak_q_pa=mean(peak, "q_pa"), axial_strain_at_peak=mean(peak, "axial_strain"),
    sigma3_at_peak_pa=mean(peak, "sigma3_pa"), sigma1_at_peak_pa=mean(peak, "sigma1_pa"),
    critical_q_pa=mean(tail, "q_pa"), critical_volumetric_strain=mean(tail, "volumetric_strain"),
    max_confining_error=max(abs(p["sigma3_pa"] / SIGMA3 - 1.0) for p in points),
    volumetric_strain_at={"%g" % e: ev_at(e) for e in (0.02, 0.05, 0.10, 0.15)},
    final_axial_strain=points[-1]["axial_strain"], final_volumetric_strain=points[-1]["volumetric_strain"],
    rows=len(points), shear_stopped_by=shear_stop,
    steps=dict(consolidation=cons_steps, shear=O.iter - shear_iter0, total=O.iter),
    simulated_time_s=O.time,
    wall_time_s=dict(consolidation=cons_wall, shear=shear_wall, total=elapsed()),
    cpu_time_s=time.process_time() - cpu0,
    threads=O.numThreads,
)
with open(os.path.join(OUTDIR, tag + ".json"), "w") as f:
    json.dump(out, f, indent=1)
print(json.dumps(out, indent=1))
