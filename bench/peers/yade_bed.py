# -*- coding: utf-8 -*-
"""Timing run of YADE on a bed of spheres read from a CSV (the peer comparison of issue 5).

Usage (one thread, batch):
    yade -n -j1 -x bench/peers/yade_bed.py BED.csv LX LY LZ DT WARMUP STEPS OUT.json [VERLET]

BED.csv   spheres, header x_m,y_m,z_m,radius_m (as written by `dem bench --bed-out`)
LX LY LZ  box: floor z=0, side walls x=0, x=LX, y=0, y=LY, height LZ (m)
DT        time step (s); 0 means 0.5 * PWaveTimeStep()
WARMUP    untimed steps first (contact histories form)
STEPS     timed steps
OUT.json  result file
VERLET    collider Verlet distance in m (default 0.1 * smallest radius; a negative
          value is passed as is to YADE, e.g. -0.5 = YADE's default 0.5 * min radius)

The bed material and law are the ones of the project's bed: CohFrictMat with
E = 2.16e6 Pa, poisson (ks/kn) 0.3, density 2500, friction 0.5, rolling and
twisting resistance (eta 0.05, alpha 2.0), no cohesion; Cundall damping 0.4.
Only the STEPS timed steps (one O.run call) are inside the clock.
"""
import sys, os, math, json, time

from yade import utils

args = sys.argv[1:]
if len(args) < 8:
    raise SystemExit(__doc__)
BED = args[0]
LX, LY, LZ = float(args[1]), float(args[2]), float(args[3])
DT = float(args[4])
WARMUP, STEPS = int(args[5]), int(args[6])
OUT = args[7]

E, NU, RHO, MU = 2.16e6, 0.3, 2500.0, 0.5
ETA, ALPHA = 0.05, 2.0
DAMPING = 0.4
T = 1e-3                                     # half-thickness of the wall boxes (m)

# ---------------------------------------------------------------- materials (walls share the beads')
mat = O.materials.append(CohFrictMat(
    young=E, poisson=NU, density=RHO, frictionAngle=math.atan(MU),
    etaRoll=ETA, alphaKr=ALPHA, etaTwist=ETA, alphaKtw=ALPHA,
    momentRotationLaw=True, normalCohesion=0.0, shearCohesion=0.0,
    isCohesive=False, label="bed"))

# ---------------------------------------------------------------- spheres from the CSV
spheres = []
with open(BED) as f:
    header = f.readline().strip().split(",")
    col = {name: k for k, name in enumerate(header)}
    for line in f:
        if not line.strip():
            continue
        v = line.split(",")
        spheres.append((float(v[col["x_m"]]), float(v[col["y_m"]]), float(v[col["z_m"]]),
                        float(v[col["radius_m"]])))
ids = [O.bodies.append(utils.sphere((x, y, z), r, material=mat)) for x, y, z, r in spheres]
rmin = min(s[3] for s in spheres)
VERLET = float(args[8]) if len(args) > 8 else 0.1 * rmin

# ---------------------------------------------------------------- walls: thin fixed boxes whose inner faces
# are the planes z=0, x=0, x=LX, y=0, y=LY (the floor overhangs the side walls)
zc, zh = 0.5 * LZ, 0.5 * LZ
walls = [
    utils.box(center=(0.5 * LX, 0.5 * LY, -T), extents=(0.5 * LX + 2 * T, 0.5 * LY + 2 * T, T), fixed=True, material=mat),
    utils.box(center=(-T, 0.5 * LY, zc), extents=(T, 0.5 * LY + 2 * T, zh), fixed=True, material=mat),
    utils.box(center=(LX + T, 0.5 * LY, zc), extents=(T, 0.5 * LY + 2 * T, zh), fixed=True, material=mat),
    utils.box(center=(0.5 * LX, -T, zc), extents=(0.5 * LX, T, zh), fixed=True, material=mat),
    utils.box(center=(0.5 * LX, LY + T, zc), extents=(0.5 * LX, T, zh), fixed=True, material=mat),
]
for w in walls:
    O.bodies.append(w)

# ---------------------------------------------------------------- engines (as bench/yade/repose.py)
collider = InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()], verletDist=VERLET)
O.engines = [
    ForceResetter(),
    collider,
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Box_Sphere_ScGeom6D()],
        [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=False, setCohesionOnNewContacts=False)],
        [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(always_use_moment_law=True, useIncrementalForm=True)],
    ),
    NewtonIntegrator(damping=DAMPING, gravity=(0, 0, -9.81)),
]
O.dt = DT if DT > 0 else 0.5 * utils.PWaveTimeStep()


# ---------------------------------------------------------------- sanity measures (outside the clock)
def state():
    sph = set(ids)
    n_ss = n_sw = 0
    kn_ss = kn_sw = None
    for i in O.interactions:
        if not i.isReal:
            continue
        a, b = i.id1 in sph, i.id2 in sph
        if a and b:
            n_ss += 1
            kn_ss = i.phys.kn
        elif a or b:
            n_sw += 1
            kn_sw = i.phys.kn
    vmax, ek = 0.0, 0.0
    for k in ids:
        s = O.bodies[k].state
        v = s.vel.norm()
        vmax = max(vmax, v)
        ek += 0.5 * s.mass * v * v + 0.5 * s.inertia[0] * s.angVel.squaredNorm()
    zs = [O.bodies[k].state.pos[2] for k in ids]
    return {"step": O.iter, "contacts_sphere_sphere": n_ss, "contacts_sphere_wall": n_sw,
            "contacts": n_ss + n_sw, "potential_interactions": len(O.interactions),
            "kinetic_energy_J": ek, "max_speed_m_s": vmax, "mean_z_m": sum(zs) / len(zs),
            "min_z_m": min(zs), "kn_sphere_sphere": kn_ss, "kn_sphere_wall": kn_sw}


t_setup = time.time()
O.run(WARMUP, True)
after_warmup = state()
t0 = time.time()
O.run(STEPS, True)
wall = time.time() - t0
after_timed = state()

n = len(ids)
res = {
    "code": "yade", "version": yade.config.version if hasattr(yade, "config") else "?",
    "particles": n, "steps": STEPS, "warmup_steps": WARMUP,
    "threads": O.numThreads if hasattr(O, "numThreads") else 1,
    "dt_s": O.dt, "box_m": [LX, LY, LZ], "verlet_dist_m": VERLET,
    "wall_s": wall, "particle_steps_per_s": n * STEPS / wall,
    "us_per_particle_step": 1e6 * wall / (n * STEPS),
    "contacts": after_warmup["contacts"],
    "after_warmup": after_warmup, "after_timed": after_timed,
    "warmup_wall_s": t0 - t_setup,
}
with open(OUT, "w") as f:
    json.dump(res, f, indent=1)
print("yade: %d spheres, %d steps in %.3f s: %.4g particle-steps/s, contacts %d (ss %d, sw %d)"
      % (n, STEPS, wall, res["particle_steps_per_s"], after_warmup["contacts"],
         after_warmup["contacts_sphere_sphere"], after_warmup["contacts_sphere_wall"]))
