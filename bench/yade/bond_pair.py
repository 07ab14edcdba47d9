# -*- coding: utf-8 -*-
"""A bonded pair of spheres driven through a fixed motion program in YADE 2023.02a, for the
side-by-side check of the cohesive-frictional law (tests/tests/yade_bond_pair.rs replays the
same programs in our engine and compares every step).

Run from the repository root:  yade -n -j1 -x bench/yade/bond_pair.py [OUTDIR]
It writes OUTDIR/bond_pair_<scenario>.csv (default OUTDIR: bench/yade/results) with one row
per step: step, overlap_m (the geometry the law saw), normal_force_n (compression positive),
shear_force_n, unp_m (YADE's plastic normal displacement), bonded (1: intact bond),
exists (1: the interaction is real after the step).

Both spheres are `fixed` (their velocities are prescribed, no forces move them, no gravity);
sphere 1 stays at the origin and sphere 2 moves each step along the line of centres ("pull",
"push") or perpendicular to it about z ("orbit"). The pair is bonded with setCohesionNow at
its initial overlap, so the bond keeps the compression it carries then.
"""
import math
import os
import sys

from yade import O, utils
from yade.wrapper import (CohFrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom6D,
                          Ip2_CohFrictMat_CohFrictMat_CohFrictPhys,
                          Law2_ScGeom6D_CohFrictPhys_CohesionMoment, NewtonIntegrator)

R = 0.01                  # radius of both spheres, m
E = 1e7                   # contact Young's modulus, Pa (kn = E R = 1e5 N/m)
NU = 0.3                  # ks/kn
RHO = 2500.0              # kg/m3
MU = 0.5                  # friction coefficient
COHESION = 1e5            # normal and shear cohesion, Pa (adhesions C R^2 = 10 N)
DT = 2e-5                 # time step, s
OVERLAP0 = 1e-5           # initial overlap, m
NORMAL_STEP = 1e-6        # pull/push displacement per step, m
ORBIT_STEP = 2e-6         # orbit displacement per step, m

# scenario: (fragile, unpMax (None: leave YADE's default), avoidGranularRatcheting, phases)
SCENARIOS = {
    "tension_fragile": (True, None, True, [("pull", 150), ("push", 60), ("pull", 330)]),
    "tension_plastic": (False, 3e-4, True, [("pull", 150), ("push", 60), ("pull", 330)]),
    "shear_fragile": (True, None, True, [("push", 100), ("orbit", 400)]),
    "shear_fragile_contact_points": (True, None, False, [("push", 100), ("orbit", 400)]),
    "shear_plastic": (False, -1.0, True, [("push", 100), ("orbit", 400)]),
    "shear_in_tension_fragile": (True, None, True, [("pull", 60), ("orbit", 300)]),
    "shear_in_tension_plastic": (False, -1.0, True, [("pull", 60), ("orbit", 300)]),
}


def run(name, fragile, unp_max, ratcheting, phases, outdir):
    O.reset()
    mat = O.materials.append(CohFrictMat(
        young=E, poisson=NU, density=RHO, frictionAngle=math.atan(MU),
        normalCohesion=COHESION, shearCohesion=COHESION, isCohesive=True, fragile=fragile,
        momentRotationLaw=True, etaRoll=0.05, alphaKr=2.0, etaTwist=0.05, alphaKtw=2.0))
    b1 = O.bodies.append(utils.sphere((0, 0, 0), R, material=mat, fixed=True))
    b2 = O.bodies.append(utils.sphere((2 * R - OVERLAP0, 0, 0), R, material=mat, fixed=True))
    ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=False, setCohesionOnNewContacts=False)
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(avoidGranularRatcheting=ratcheting)], [ip2],
                        [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(always_use_moment_law=True,
                                                                   useIncrementalForm=True)]),
        NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
    ]
    O.dt = DT
    O.run(1, True)               # the interaction forms
    ip2.setCohesionNow = True
    O.run(1, True)               # the bond forms, keeping the force of the contact
    ip2.setCohesionNow = False
    i = O.interactions[b1, b2]
    assert i.isReal and not i.phys.cohesionBroken, "the pair is bonded"
    if unp_max is not None:
        i.phys.unpMax = unp_max
    rows = []
    step = 0
    for kind, count in phases:
        for _ in range(count):
            d = O.bodies[b2].state.pos - O.bodies[b1].state.pos
            d.normalize()
            if kind == "pull":
                v = d * (NORMAL_STEP / DT)
            elif kind == "push":
                v = -d * (NORMAL_STEP / DT)
            else:
                v = (utils.Vector3(0, 0, 1).cross(d)) * (ORBIT_STEP / DT)
            O.bodies[b2].state.vel = v
            O.step()
            step += 1
            i = O.interactions[b1, b2] if O.interactions.has(b1, b2) else None
            if i is not None and i.isReal:
                fn = i.phys.normalForce.dot(i.geom.normal)
                rows.append((step, i.geom.penetrationDepth, fn, i.phys.shearForce.norm(), i.phys.unp,
                             0 if i.phys.cohesionBroken else 1, 1))
            else:
                rows.append((step, float("nan"), 0.0, 0.0, 0.0, 0, 0))
    path = os.path.join(outdir, "bond_pair_%s.csv" % name)
    with open(path, "w") as f:
        f.write("step,overlap_m,normal_force_n,shear_force_n,unp_m,bonded,exists\n")
        for r in rows:
            f.write("%d,%.17g,%.17g,%.17g,%.17g,%d,%d\n" % r)
    print("%s: %d steps, written %s" % (name, step, path))


outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join("bench", "yade", "results")
os.makedirs(outdir, exist_ok=True)
for name, (fragile, unp_max, ratcheting, phases) in SCENARIOS.items():
    run(name, fragile, unp_max, ratcheting, phases, outdir)
